"""The rule interpreter: every kind of phrasing the issue lists, plus the conformance kit."""

from __future__ import annotations

import pytest
from poel_llm_rule import RuleInterpreter

from poel_core.records import SceneObject
from poel_core.testing import InterpreterConformance, check_interpreter
from poel_core.testing.checks import REFERENCE_OBJECTS

ALL = ("red_cube", "green_cube", "blue_cube", "left_box", "right_box")


def ask(text: str, objects=REFERENCE_OBJECTS):
    return RuleInterpreter().interpret(text, list(objects))


@pytest.mark.parametrize(
    "text,expected",
    [
        # colours and synonyms
        ("learn to manipulate blue objects", {"blue_cube"}),
        ("play with the crimson one", {"red_cube"}),
        ("learn about emerald things", {"green_cube"}),
        ("touch the gray box", {"right_box"}),
        # kinds and plurals
        ("learn to stack cubes", {"red_cube", "green_cube", "blue_cube"}),
        ("move the blocks", {"red_cube", "green_cube", "blue_cube"}),
        ("learn to use the boxes", {"left_box", "right_box"}),
        ("explore the containers", {"left_box", "right_box"}),
        ("the left box", {"left_box"}),
        # all / everything
        ("learn everything", set(ALL)),
        ("manipulate all objects", set(ALL)),
        # exclusions
        ("everything except the red one", set(ALL) - {"red_cube"}),
        ("not the green cube", set(ALL) - {"green_cube"}),
        ("play with all the cubes, but not the green cube", {"red_cube", "blue_cube"}),
        ("all cubes other than the blue one", {"red_cube", "green_cube"}),
        ("everything apart from the boxes", {"red_cube", "green_cube", "blue_cube"}),
        ("all cubes, no boxes, and not the red one", {"green_cube", "blue_cube"}),
        ("anything but the red cube", set(ALL) - {"red_cube"}),
        # several objects in one sentence
        ("pick up the blue cube and the red cube", {"blue_cube", "red_cube"}),
        ("learn to stack the red and green blocks", {"red_cube", "green_cube"}),
        ("learn to stack the green cube on the blue one", {"green_cube", "blue_cube"}),
        ("use the red and blue cubes", {"red_cube", "blue_cube"}),
        ("put the red cube into the left box", {"red_cube", "left_box"}),
        # capitalisation and punctuation
        ("LEARN TO MANIPULATE BLUE OBJECTS!!!", {"blue_cube"}),
        ("Blue-cube, please.", {"blue_cube"}),
    ],
)
def test_phrasings(text, expected):
    got = ask(text)
    assert got.matched
    assert set(got.relevant) == expected, got.rationale


@pytest.mark.parametrize("text", ["learn to dance", "", "manipulate the purple cube", "everything except everything"])
def test_no_match_is_explicit(text):
    got = ask(text)
    assert got.matched is False and got.relevant == ()
    assert "no " in got.rationale  # says what was not found


def test_rationale_names_the_choice():
    got = ask("everything except the red one")
    assert "excluding" in got.rationale and "red" in got.rationale


def test_unfamiliar_scene_words_come_from_objects():
    objects = [
        SceneObject("yellow_ball", "yellow", "ball", (0.1,) * 3),
        SceneObject("black_mug", "black", "mug", (0.1,) * 3),
    ]
    assert ask("learn to throw balls", objects).relevant == ("yellow_ball",)
    assert ask("the black mug only", objects).relevant == ("black_mug",)


def test_order_follows_the_scene():
    assert ask("the blue cube and the red cube").relevant == ("red_cube", "blue_cube")


def test_rejects_options():
    with pytest.raises(TypeError, match="no options"):
        RuleInterpreter(temperature=0.5)


def test_check_function_outside_pytest():
    check_interpreter(RuleInterpreter(), {"exact"})


class TestRuleConformance(InterpreterConformance):
    capabilities = {"text", "exact"}

    @pytest.fixture
    def interpreter(self):
        return RuleInterpreter()
