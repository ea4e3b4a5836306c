"""Real espeak-ng speech through the real tiny.en model: purposes kept, everything else refused."""

from __future__ import annotations

import subprocess

import pytest
from poel_stt_speech import audio
from poel_stt_speech.synth import Voice, noise
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import PoelError
from poel_core.registry import create
from poel_core.speech import SpeechToText

VOICE = Voice("en-us")


def _relevant(text: str) -> set[str]:
    return set(create("interpreter", "rule").interpret(text, list(DEFAULT_SCENE.objects)).relevant)


def test_satisfies_the_protocol(whisper):
    assert isinstance(whisper, SpeechToText) and whisper.name == "whisper" and whisper.mode == "scene"


def test_a_scene_purpose_is_heard_word_for_word(whisper, say):
    got = whisper.transcribe(say("pick up the red cube", VOICE))
    assert got.text == "pick up the red cube" and got.source == "speech" and 0.0 < got.confidence <= 1.0


@pytest.mark.parametrize("text,relevant", [
    ("I want the robot to play with the green cube and the red one", {"green_cube", "red_cube"}),
    ("teach yourself to carry the red brick to the grey bin", {"red_cube", "right_box"}),
])
def test_a_purpose_in_free_words_selects_its_objects(whisper, say, text, relevant):
    assert _relevant(whisper.transcribe(say(text, VOICE)).text) == relevant


@pytest.mark.parametrize("text,reason", [
    ("what time is it", "question"),
    ("my favourite colour is blue", "no task"),
    ("open the door please", "no task"),
])
def test_what_is_not_a_purpose_is_refused_with_the_reason(whisper, say, text, reason):
    with pytest.raises(PoelError, match=reason) as info:
        whisper.transcribe(say(text, VOICE))
    assert "no purpose in" in info.value.message and "pick up the red cube" in info.value.hint


def test_noise_and_silence_are_refused(whisper):
    with pytest.raises(PoelError, match="no purpose"):
        whisper.transcribe(noise("white noise"))
    with pytest.raises(PoelError, match="silent"):
        whisper.transcribe(noise("silence"))


def test_any_rate_and_channel_count_is_resampled(whisper, say, tmp_path):
    source = say("push the green cube", VOICE)
    for name, args in {"44k1-stereo": ["-r", "44100", "-c", "2"], "8k-mono": ["-r", "8000", "-c", "1"],
                       "48k-4ch-float": ["-r", "48000", "-c", "4", "-e", "floating-point", "-b", "32"]}.items():
        out = tmp_path / f"{name}.wav"
        subprocess.run(["sox", str(source), *args, str(out)], check=True)
        clip = audio.load(out)
        assert abs(clip.seconds - audio.load(source).seconds) < 0.01
        assert _relevant(whisper.transcribe(clip).text) == {"green_cube"}, name


def test_open_mode_decodes_without_the_scene_prompt(say):
    stt = create("speech", "whisper", mode="open")
    assert _relevant(stt.transcribe(say("I'd like it to practise with the green block", VOICE)).text) == {
        "green_cube"}
