"""Entry point: the ``whisper`` speech backend.

Whisper lives in its own package, not in ``poel-stt-speech``, because of
what it brings: faster-whisper pulls CTranslate2, onnxruntime, PyAV and
tokenizers (about 500 MB in a virtualenv) and the model wheel is 75 MB,
while sphinx needs 30 MB. Keeping them apart lets a robot install the
light grammar-bound recogniser alone, and a broken CTranslate2 build can
only fail this plugin, never sphinx (the registry loads plugins one by
one). The package reuses ``poel-stt-speech`` for audio input, the scene
lexicon, the purpose-or-not check and the ``poel bench speech`` harness.
"""

from __future__ import annotations

import inspect

from poel_core import SpeechBackend, hookimpl
from poel_core.errors import ConfigError
from poel_core.records import Option

#: The modes and compute types, here so that listing plugins imports neither the backend nor faster-whisper.
MODES = ("scene", "open")
COMPUTE_TYPES = ("int8", "int8_float32", "float32")
#: Who else reads the clip against the scene grammar when none of Whisper's hypotheses is a grammar sentence.
SECOND_OPINIONS = ("sphinx", "none")
#: Nats per token by which a grammar sentence may be less likely than Whisper's best guess and still win
#: (why this value: :mod:`.grammar_choice`).
MARGIN = 2.0

#: ``--set speech.<name>=V`` (and ``--option``/``--model`` on poel listen): the factory's keyword arguments.
OPTIONS = (
    Option("model", str, None, "CTranslate2 Whisper model folder, or a size already in the local cache "
                               "(default: the bundled tiny.en; never downloaded)"),
    Option("mode", str, "scene", "scene: the scene's objects, verbs and noun phrases as prompt; open: none",
           MODES),
    Option("cpu_threads", int, 1, "CPU threads of the decoder"),
    Option("beam_size", int, 5, "beam width (1: greedy, faster)"),
    Option("compute_type", str, "int8", "CTranslate2 compute type", COMPUTE_TYPES),
    Option("check", bool, True, "refuse transcripts that are not purposes (small talk, questions, noise)"),
    Option("hotwords", bool, False, "also pass the scene's words as hotwords in scene mode (measured no better)"),
    Option("language", str, "en", "spoken language (tiny.en knows only English)"),
    Option("grammar", bool, True, "scene mode: prefer a scene-grammar sentence (from the beam or the second "
                                  "opinion) that Whisper finds within margin of its best guess"),
    Option("second_opinion", str, "sphinx", "recogniser asked for a grammar sentence when the beam has none",
           SECOND_OPINIONS),
    Option("margin", float, MARGIN, "nats per token a grammar sentence may trail Whisper's best guess and win"),
)


def _whisper(**options: object):
    from .backend import WhisperSpeech

    unknown = sorted(set(options) - set(inspect.signature(WhisperSpeech).parameters))
    if unknown:
        raise ConfigError(f"unknown whisper option(s): {', '.join(unknown)}",
                          f"choose from: {', '.join(o.name for o in OPTIONS)}")
    return WhisperSpeech(**options)


@hookimpl
def poel_speech():
    return [SpeechBackend("whisper", _whisper,
                          "Whisper tiny.en (bundled) or a local CTranslate2 model, offline, open vocabulary; "
                          "mode=scene (prompt from the scene) or open",
                          {"offline", "open-vocabulary", "file", "microphone", "purpose-check"}, OPTIONS)]
