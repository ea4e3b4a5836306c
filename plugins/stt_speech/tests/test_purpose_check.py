"""Purpose or not, on text: what an open-vocabulary recogniser's transcript must pass."""

from __future__ import annotations

import pytest
from poel_stt_speech.phrases import load_distractors, load_free_phrases, load_phrases
from poel_stt_speech.purpose_check import check
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.speech import scene_vocabulary

VOCAB = scene_vocabulary(DEFAULT_SCENE.objects)


@pytest.mark.parametrize("phrase", load_phrases() + load_free_phrases(), ids=lambda p: p.text)
def test_every_purpose_of_the_set_is_a_purpose(phrase):
    assert check(phrase.text, VOCAB).purpose


@pytest.mark.parametrize("text", load_distractors())
def test_no_distractor_is_a_purpose(text):
    verdict = check(text, VOCAB)
    assert not verdict.purpose and verdict.reason


@pytest.mark.parametrize("text,reason", [
    ("", "nothing was said"),
    ("What time is it?", "question"),
    ("Is it raining?", "question"),
    ("where is the red cube", "question"),
    ("Thank you.", "no task"),
    ("I like the blue one", "no task"),
    ("pick it up", "names nothing in the scene"),
    ("lift the yellow ball", "names nothing in the scene"),  # not in this scene
])
def test_the_reason_is_given(text, reason):
    verdict = check(text, VOCAB)
    assert not verdict.purpose and reason in verdict.reason


@pytest.mark.parametrize("text", ["Can you pick up the red cube?", "could you please push the blue block",
                                  "Grabbing the green cube.", "She pushed the boxes"])
def test_requests_and_inflections_are_purposes(text):
    assert check(text, VOCAB).purpose


def test_the_scene_decides_what_an_object_is():
    ball = ["yellow", "ball", "balls"]
    assert check("lift the yellow ball", ball).purpose and not check("lift the yellow ball", VOCAB).purpose
