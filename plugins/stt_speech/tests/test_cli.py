"""The commands: listen, purpose --audio, bench speech; user errors exit 2 with one line."""

from __future__ import annotations

import json

import pytest

from poel_core.cli.main import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_listen_prints_the_purpose(capsys, say):
    code, out, _ = run(capsys, "listen", "--audio", str(say("pick up the red cube")), "--speech", "sphinx")
    assert code == 0 and out.startswith("pick up the red cube")


def test_listen_json(capsys, say):
    code, out, _ = run(capsys, "listen", "--audio", str(say("sort the cubes into the boxes")), "--json",
                       "--speech", "sphinx")
    payload = json.loads(out)
    assert code == 0
    assert payload["text"] == "sort the cubes into the boxes"
    assert payload["source"] == "speech" and payload["mode"] == "scene" and payload["backend"] == "sphinx"
    assert payload["seconds"] > 1.0
    assert set(payload["relevant"]) == {"red_cube", "green_cube", "blue_cube", "left_box", "right_box"}


def test_listen_open_mode(capsys, say):
    code, out, _ = run(capsys, "listen", "--audio", str(say("learn to lift the blue and red cubes")),
                       "--mode", "open", "--json", "--speech", "sphinx")
    assert code == 0 and json.loads(out)["mode"] == "open" and json.loads(out)["text"]


def test_listen_with_other_scene_objects(capsys, say):
    code, out, _ = run(capsys, "listen", "--audio", str(say("push the yellow ball")), "--objects",
                       "yellow_ball,red_cube", "--speech", "sphinx")
    assert code == 0 and out.startswith("push the yellow ball")


def test_purpose_from_audio_runs_the_interpreter(capsys, say):
    code, out, _ = run(capsys, "purpose", "--audio", str(say("put the green cube in the grey box")), "--json",
                       "--speech", "sphinx")
    payload = json.loads(out)
    assert code == 0 and payload["source"] == "speech"
    assert set(payload["relevant"]) == {"green_cube", "right_box"}


@pytest.mark.parametrize(
    "argv,message",
    [
        (["listen"], "no audio source"),
        (["listen", "--audio", "/no/such.wav"], "does not exist"),
        (["listen", "--audio", "FILE", "--speech", "vosk"], "POEL_VOSK_MODEL"),
        (["listen", "--audio", "FILE", "--speech", "klingon"], "unknown speech 'klingon'"),
        (["listen", "--audio", "FILE", "--mode", "dictation"], "invalid choice"),
        (["bench", "speech", "--modes", "dictation"], "unknown mode"),
        (["bench", "speech", "--set", "speech.grammar=false"], "exactly one backend"),
        (["bench", "speech", "--speech", "sphinx", "--set", "speech.grammar=false"], "no option 'grammar'"),
    ],
)
def test_user_errors_exit_2_with_one_line(capsys, say, argv, message, monkeypatch):
    monkeypatch.delenv("POEL_VOSK_MODEL", raising=False)
    argv = [str(say("lift the blue cube")) if a == "FILE" else a for a in argv]
    code, out, err = run(capsys, *argv)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


def test_unreadable_and_silent_audio_exit_2(capsys, tmp_path, say):  # say: fails with a hint without sox
    import subprocess

    bad = tmp_path / "bad.wav"
    bad.write_bytes(b"RIFF....WAVEnope")
    code, _, err = run(capsys, "listen", "--audio", str(bad))
    assert code == 2 and "cannot read" in err
    quiet = tmp_path / "quiet.wav"
    subprocess.run(["sox", "-n", "-r", "16000", "-c", "1", "-b", "16", str(quiet), "trim", "0", "1"], check=True)
    code, _, err = run(capsys, "listen", "--audio", str(quiet))
    assert code == 2 and "silent" in err
    code, _, err = run(capsys, "purpose", "--audio", str(quiet))
    assert code == 2 and "silent" in err


def test_speech_nothing_recognised_exits_2(capsys, say):
    code, _, err = run(capsys, "listen", "--audio", str(say("hello how are you")), "--speech", "sphinx")
    assert code == 2 and "no purpose recognised" in err


def test_bench_speech_json_covers_every_backend_and_mode(capsys, say):
    code, out, err = run(capsys, "bench", "speech", "--json", "--limit", "2", "--voices", "en-us",
                         "--speech", "sphinx,whisper", "--trials")
    report = json.loads(out)
    assert code == 0 and report["phrases"] == 4 and report["free_phrases"] == 2
    assert "sphinx / scene / en-us" in err  # progress on stderr
    runs = {(r["backend"], r["mode"]): r for r in report["runs"]}
    assert set(runs) == {(b, m) for b in ("sphinx", "whisper") for m in ("scene", "open")}
    for r in runs.values():
        for group in ("grammar", "free"):
            g = r[group]
            assert g["sentences"] == 2 and 0.0 <= g["sentence_accuracy"] <= 1.0 and g["wer"] >= 0.0
            assert g["object_accuracy"] == g["objects_right"] / 2
        assert r["realtime_factor"] > 0.0 and r["cpu_realtime_factor"] > 0.0
        assert len(r["trials"]) == 4 and r["distractors"] == 2 + 3  # two sentences, three noises
        assert all(t["objects_right"] is False for t in r["trials"] if t["heard"] is None)
    assert runs[("sphinx", "scene")]["grammar"]["sentence_accuracy"] > runs[("sphinx", "open")]["grammar"][
        "sentence_accuracy"]
    assert runs[("whisper", "scene")]["free"]["object_accuracy"] > runs[("sphinx", "scene")]["free"][
        "object_accuracy"]
    assert {(row["backend"], row["mode"]) for row in report["summary"]} == set(runs)
    assert (report["best"]["backend"], report["best"]["mode"]) in runs


def test_bench_speech_table_and_skipped_backends(capsys, say, monkeypatch):
    monkeypatch.delenv("POEL_VOSK_MODEL", raising=False)
    code, out, _ = run(capsys, "bench", "speech", "--limit", "1", "--voices", "en-us", "--speech", "sphinx,vosk",
                       "--modes", "scene")
    assert code == 0 and "vosk: not measured" in out and "needs a local model" in out
    assert "sphinx   scene" in out and "best: sphinx / scene" in out
