"""poel listen / purpose / run with --speech whisper; every bad input exits 2 with one line."""

from __future__ import annotations

import json
import subprocess

import pytest
from poel_stt_speech.synth import Voice

from poel_core.cli.main import main

VOICE = Voice("en-us")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_listen_json_gives_the_relevant_objects_of_a_free_purpose(capsys, say, whisper):
    wav = say("I want the robot to play with the green cube and the red one", VOICE)
    code, out, _ = run(capsys, "listen", "--audio", str(wav), "--speech", "whisper", "--json")
    payload = json.loads(out)
    assert code == 0 and payload["backend"] == "whisper" and payload["source"] == "speech"
    assert set(payload["relevant"]) == {"green_cube", "red_cube"}


def test_listen_from_the_microphone(capsys, say, whisper, monkeypatch):
    from poel_stt_speech import audio

    recorded = audio.load(say("lift the blue cube", VOICE))  # what the microphone would deliver: no mic here
    monkeypatch.setattr(audio, "record", lambda seconds, device=None: recorded)
    code, out, _ = run(capsys, "listen", "--mic", "--speech", "whisper", "--seconds", "3")
    assert code == 0 and out.startswith("lift the blue cube") and "relevant: blue_cube" in out


def test_purpose_from_audio_with_whisper(capsys, say, whisper):
    wav = say("work on moving the grey container", VOICE)
    code, out, _ = run(capsys, "purpose", "--audio", str(wav), "--speech", "whisper", "--json")
    assert code == 0 and json.loads(out)["relevant"] == ["right_box"]


def test_run_takes_a_spoken_purpose_with_whisper(capsys, say, whisper, tmp_path):
    wav = say("learn to lift the blue and red cubes", VOICE)
    code, _, err = run(capsys, "run", "--sim", "pybullet", "--agent", "random", "--config", "smoke",
                       "--method", "poel", "--purpose-audio", str(wav), "--speech", "whisper", "--steps", "40",
                       "--logdir", str(tmp_path / "run"), "--no-progress")
    saved = json.loads((tmp_path / "run" / "purpose.json").read_text())
    assert code == 0, err
    assert saved["source"] == "speech" and set(saved["interpretation"]["relevant"]) == {"red_cube", "blue_cube"}
    code, _, err = run(capsys, "run", "--sim", "pybullet", "--agent", "random", "--config", "smoke",
                       "--method", "poel", "--purpose-audio", str(wav), "--speech", "whisper", "--steps", "40",
                       "--set", f"speech.model={tmp_path / 'nowhere'}", "--logdir", str(tmp_path / "run2"),
                       "--no-progress")
    assert code == 2 and "nowhere" in err and "does not exist" in err  # --set speech.model reaches the factory


def _files(tmp_path, say):
    good = say("push the green cube", VOICE)
    files = {"empty": tmp_path / "empty.wav", "truncated": tmp_path / "cut.wav", "not-wav": tmp_path / "notes.wav",
             "silent": tmp_path / "quiet.wav"}
    files["empty"].write_bytes(b"")
    files["truncated"].write_bytes(good.read_bytes()[:20000])
    files["not-wav"].write_text("learn to manipulate blue objects\n")
    subprocess.run(["sox", "-n", "-r", "16000", "-c", "1", "-b", "16", str(files["silent"]), "trim", "0", "1"],
                   check=True)
    return files


@pytest.mark.parametrize("kind,message", [
    ("empty", "is empty (0 bytes)"), ("truncated", "is truncated"), ("not-wav", "cannot read"),
    ("silent", "is silent"),
])
def test_bad_audio_exits_2_with_one_line(capsys, tmp_path, say, kind, message):
    path = _files(tmp_path, say)[kind]
    for argv in (["listen", "--audio", str(path), "--speech", "whisper"],
                 ["purpose", "--audio", str(path), "--speech", "whisper"]):
        code, _, err = run(capsys, *argv)
        assert code == 2 and message in err and len(err.strip().splitlines()) == 1, (argv, err)


def test_small_talk_and_a_missing_model_exit_2(capsys, say, whisper, tmp_path):
    code, _, err = run(capsys, "listen", "--audio", str(say("hello how are you", VOICE)), "--speech", "whisper")
    assert code == 2 and "no purpose in" in err and len(err.strip().splitlines()) == 1
    code, _, err = run(capsys, "listen", "--audio", str(say("push the green cube", VOICE)), "--speech", "whisper",
                       "--model", str(tmp_path / "missing"))
    assert code == 2 and "missing" in err and "does not exist" in err and len(err.strip().splitlines()) == 1


def test_set_speech_options_reach_the_backend(capsys, say, whisper, tmp_path):
    wav = str(say("push the green cube", VOICE))
    code, out, _ = run(capsys, "listen", "--audio", wav, "--speech", "whisper", "--set", "speech.beam_size=1",
                       "--set", f"speech.model={whisper.path}", "--json")
    assert code == 0 and json.loads(out)["relevant"] == ["green_cube"]
    code, _, err = run(capsys, "purpose", "--audio", wav, "--speech", "whisper", "--set",
                       f"speech.model={tmp_path / 'nowhere'}")
    assert code == 2 and "nowhere" in err and "does not exist" in err
    code, _, err = run(capsys, "listen", "--audio", wav, "--speech", "whisper", "--set", "speech.beam_size=wide")
    assert code == 2 and "speech.beam_size" in err
