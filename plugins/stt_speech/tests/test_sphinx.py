"""Sphinx on synthesised purposes: every phrasing of the package's set, refusals, modes and the protocol."""

from __future__ import annotations

import pytest
from poel_stt_speech import audio
from poel_stt_speech.grammar import words_of
from poel_stt_speech.metrics import edit_distance
from poel_stt_speech.phrases import load_distractors, load_phrases
from poel_stt_speech.sphinx import SphinxSpeech
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import ConfigError, PoelError
from poel_core.records import Purpose, SceneObject
from poel_core.registry import create, get_registry
from poel_core.speech import SpeechToText, scene_vocabulary

PHRASES = load_phrases()
OBJECTS = list(DEFAULT_SCENE.objects)
VOCABULARY = scene_vocabulary(OBJECTS)


@pytest.fixture(scope="module")
def heard(say, sphinx_scene):
    """What scene-mode sphinx hears for every phrase: text -> Purpose, or the PoelError it raised."""
    out: dict[str, Purpose | PoelError] = {}
    for p in PHRASES:
        try:
            out[p.text] = sphinx_scene.transcribe(say(p.text), vocabulary=VOCABULARY)
        except PoelError as exc:
            out[p.text] = exc
    return out


def test_the_set_has_enough_variety():
    assert len(PHRASES) >= 20
    firsts = {p.words[0] for p in PHRASES}
    assert len(firsts) >= 8  # verbs, "learn", and fronted objects or places
    colours = {w for p in PHRASES for w in p.words if w in {"red", "green", "blue", "brown", "grey"}}
    assert colours == {"red", "green", "blue", "brown", "grey"}
    assert {"cube", "cubes", "box", "boxes", "objects", "everything"} <= {w for p in PHRASES for w in p.words}


@pytest.mark.parametrize("phrase", PHRASES, ids=[p.text for p in PHRASES])
def test_each_phrase_is_heard_closely_and_means_the_same_objects(phrase, heard):
    """At most two word errors, and the rule interpreter reads the same objects from what was heard."""
    got = heard[phrase.text]
    assert isinstance(got, Purpose), f"refused: {got}"
    assert got.source == "speech"
    assert edit_distance(phrase.words, words_of(got.text)) <= 2, got.text
    meaning = create("interpreter", "rule").interpret(got.text, OBJECTS)
    assert set(meaning.relevant) == set(phrase.relevant), (got.text, meaning.rationale)


def test_scene_mode_sentence_accuracy_meets_the_target(heard):
    exact = [p for p in PHRASES if isinstance(heard[p.text], Purpose) and words_of(heard[p.text].text) == p.words]
    misses = {p.text: getattr(heard[p.text], "text", None) for p in PHRASES if p not in exact}
    assert len(exact) / len(PHRASES) >= 0.9, misses


def test_confidence_is_a_probability_when_given(heard):
    figures = [h.confidence for h in heard.values() if isinstance(h, Purpose) and h.confidence is not None]
    assert len(figures) >= len(PHRASES) // 2
    assert all(0.0 <= c <= 1.0 for c in figures)


def test_most_sentences_that_are_not_purposes_are_refused(say, sphinx_scene):
    refused = []
    for text in load_distractors():
        try:
            sphinx_scene.transcribe(say(text), vocabulary=VOCABULARY)
        except PoelError as exc:
            assert "no purpose recognised" in exc.message and exc.hint
            refused.append(text)
    assert len(refused) >= len(load_distractors()) // 2, refused


def test_silence_and_noise_are_refused(tmp_path, sphinx_scene, say):  # say: fails with a hint without sox
    import subprocess

    silence, noise = tmp_path / "silence.wav", tmp_path / "noise.wav"
    subprocess.run(["sox", "-n", "-r", "16000", "-c", "1", "-b", "16", str(silence), "trim", "0", "2"], check=True)
    subprocess.run(["sox", "-R", "-n", "-r", "16000", "-c", "1", "-b", "16", str(noise), "synth", "2", "whitenoise",
                    "vol", "0.1"], check=True)
    with pytest.raises(PoelError, match="silent"):
        sphinx_scene.transcribe(silence)
    with pytest.raises(PoelError, match="no purpose recognised"):
        sphinx_scene.transcribe(noise)


def test_vocabulary_of_another_scene_changes_what_can_be_heard(say, sphinx_scene):
    vocabulary = scene_vocabulary([SceneObject("yellow_ball", "yellow", "ball", (0.04,) * 3),
                                   SceneObject("purple_cup", "purple", "cup", (0.05,) * 3)])
    assert sphinx_scene.transcribe(say("pick up the yellow ball"), vocabulary=vocabulary).text \
        == "pick up the yellow ball"
    heard = sphinx_scene.transcribe(say("push the purple cups"), vocabulary=vocabulary).text
    assert heard == "push the purple cups"


def test_default_vocabulary_is_the_default_scene(say, sphinx_scene):
    assert sphinx_scene.transcribe(say("lift the blue cube")).text == "lift the blue cube"


def test_a_clip_is_accepted_as_well_as_a_path(say, sphinx_scene):
    clip = audio.load(say("reach the green cube"))
    assert sphinx_scene.transcribe(clip).text == "reach the green cube"


def test_open_mode_uses_the_general_language_model(say):
    stt = create("speech", "sphinx", mode="open")
    got = stt.transcribe(say("learn to manipulate blue objects"))
    assert got.source == "speech" and got.text.strip()
    assert {"learn", "manipulate"} <= set(got.text.split())  # common words survive; scene words need the grammar


def test_backends_are_registered_and_satisfy_the_protocol():
    names = get_registry().names("speech")
    assert {"sphinx", "vosk"} <= set(names)
    assert isinstance(create("speech", "sphinx"), SpeechToText)


def test_bad_options_are_config_errors():
    with pytest.raises(ConfigError, match="unknown speech mode"):
        SphinxSpeech(mode="dictation")
    with pytest.raises(ConfigError, match="does not exist"):
        SphinxSpeech(hmm="/no/such/model")
