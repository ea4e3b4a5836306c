"""Entry point of the speech plugin: the ``sphinx`` and ``vosk`` backends and two commands.

The ``whisper`` backend is its own package, ``poel-stt-whisper`` (plugins/stt_whisper).
"""

from __future__ import annotations

from poel_core import SpeechBackend, hookimpl
from poel_core.records import Option


def _sphinx(**options: object):
    from .sphinx import SphinxSpeech

    return SphinxSpeech(**options)


def _vosk(**options: object):
    from .local_models import VoskSpeech

    return VoskSpeech(**options)


#: ``--set speech.<name>=V`` for sphinx (``decoder``, a dict of pocketsphinx settings, stays a Python-only option).
SPHINX_OPTIONS = (
    Option("mode", str, "scene", "scene: a grammar of the scene's purposes; open: the general language model",
           ("scene", "open")),
    Option("hmm", str, None, "acoustic model folder (default: pocketsphinx's en-us)"),
    Option("lm", str, None, "language model file for mode=open (default: pocketsphinx's)"),
    Option("dictionary", str, None, "pronunciation dictionary (default: pocketsphinx's)"),
    Option("nbest", int, 50, "how deep the n-best list is searched for a whole sentence of the grammar"),
)


@hookimpl
def poel_speech():
    return [
        SpeechBackend("sphinx", _sphinx, "CMU PocketSphinx, offline; mode=scene (grammar of the scene) or open",
                      {"offline", "grammar", "file", "microphone"}, SPHINX_OPTIONS),
        SpeechBackend("vosk", _vosk, "Vosk on a local model (model=PATH or POEL_VOSK_MODEL)",
                      {"offline", "local-model", "grammar", "file", "microphone"}),
    ]


@hookimpl
def poel_commands(register):
    from . import cli

    register("listen", "recognise a spoken purpose from a file or the microphone", cli.listen_args, cli.listen)
    register("bench speech", "speech recognition accuracy and speed on synthesised purposes",
             cli.bench_args, cli.bench)
