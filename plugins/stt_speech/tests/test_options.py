"""``--set speech.KEY=V``: sphinx's declared options, checked by the core's option channel."""

from __future__ import annotations

import json

from poel_stt_speech.synth import synthesize

from poel_core.cli.main import main
from poel_core.registry import get_registry


def test_sphinx_declares_the_options_of_its_constructor():
    import inspect

    from poel_stt_speech.sphinx import MODES, SphinxSpeech

    record = get_registry().get("speech", "sphinx")
    params = inspect.signature(SphinxSpeech.__init__).parameters
    for opt in record.options:  # every declared option is a keyword of the factory, with its default
        assert opt.name in params and params[opt.name].default == opt.default, opt.name
    assert record.option("mode").choices == MODES


def test_listen_takes_checked_speech_options(tmp_path, capsys):
    wav = synthesize("learn to manipulate blue objects", directory=tmp_path)
    assert main(["listen", "--audio", str(wav), "--speech", "sphinx", "--set", "speech.nbest=5", "--json"]) == 0
    assert "blue" in json.loads(capsys.readouterr().out)["text"]
    assert main(["listen", "--audio", str(wav), "--speech", "sphinx", "--set", "speech.nbest=few"]) == 2
    assert "speech.nbest expects a whole number, got 'few'" in capsys.readouterr().err
    assert main(["listen", "--audio", str(wav), "--speech", "sphinx", "--set", "speech.beam=1"]) == 2
    assert "speech 'sphinx' has no option 'beam'" in capsys.readouterr().err


def test_purpose_passes_speech_options(tmp_path, capsys):
    wav = synthesize("learn to manipulate blue objects", directory=tmp_path)
    assert main(["purpose", "--audio", str(wav), "--speech", "sphinx", "--set", "speech.mode=scene", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["relevant"] == ["blue_cube"]
    assert main(["purpose", "--audio", str(wav), "--speech", "sphinx", "--set", "speech.mode=loud"]) == 2
    assert "speech.mode is 'loud'; choose one of: scene, open" in capsys.readouterr().err
