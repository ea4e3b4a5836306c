"""The decoder's context is built from the scene, not written in."""

from __future__ import annotations

from poel_stt_whisper.prompt import goal_verbs, hotwords, initial_prompt
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.records import SceneObject
from poel_core.speech import scene_vocabulary


def _objects(*specs: tuple[str, str, str]) -> list[SceneObject]:
    return [SceneObject(name, colour, kind, (0.05, 0.05, 0.05)) for name, colour, kind in specs]


def test_the_prompt_names_the_default_scene():
    prompt = initial_prompt(scene_vocabulary(DEFAULT_SCENE.objects))
    for word in ("red", "green", "blue", "brown", "grey", "cubes", "boxes"):
        assert word in prompt


def test_another_scene_gets_its_own_words():
    vocab = scene_vocabulary(_objects(("yellow_ball", "yellow", "ball"), ("purple_cup", "purple", "cup")))
    prompt, hot = initial_prompt(vocab), hotwords(vocab)
    assert "yellow" in prompt and "balls" in prompt and "purple" in prompt and "cups" in prompt
    assert "red" not in prompt and "cube" not in prompt
    assert {"yellow", "ball", "cups"} <= set(hot.split())


def test_the_verbs_of_the_24_goals_come_first():
    verbs = goal_verbs()
    assert {"reach", "push", "pick up", "put"} <= set(verbs[:7])  # then the phrasings' own verbs
    assert len(verbs) == len(set(verbs))
