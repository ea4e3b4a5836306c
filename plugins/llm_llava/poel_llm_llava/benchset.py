"""The purposes ``poel bench interpreter`` scores, each with the objects of the default scene it is about.

Three kinds, so a score says where an interpreter is weak: ``rule`` (the
phrasings the keyword rules were written for: a colour or kind word and a
verb), ``paraphrase`` (synonyms and free wording a person might use instead)
and ``multi`` (several objects, and negations: all but some). The scene is
the paper's: red, green and blue cubes, a brown box on the left and a grey
one on the right. An answer is right when it selects exactly the expected
set (order does not matter).
"""

from __future__ import annotations

from dataclasses import dataclass

CUBES = ("red_cube", "green_cube", "blue_cube")
BOXES = ("left_box", "right_box")
ALL = (*CUBES, *BOXES)
KINDS = ("rule", "paraphrase", "multi")


@dataclass(frozen=True)
class Case:
    kind: str
    purpose: str
    expected: tuple[str, ...]


def _cases(kind: str, rows: list[tuple[str, tuple[str, ...]]]) -> list[Case]:
    return [Case(kind, purpose, expected) for purpose, expected in rows]


CASES: tuple[Case, ...] = tuple(
    _cases("rule", [
        ("learn to manipulate blue objects", ("blue_cube",)),
        ("learn to manipulate red objects", ("red_cube",)),
        ("learn to manipulate green objects", ("green_cube",)),
        ("Learn to lift the RED cube!", ("red_cube",)),
        ("lift the green cube", ("green_cube",)),
        ("push the blue cube", ("blue_cube",)),
        ("pick up the red block", ("red_cube",)),
        ("play with the cubes", CUBES),
        ("learn to use the boxes", BOXES),
        ("play with everything", ALL),
        ("learn about the left box", ("left_box",)),
        ("learn to push the grey box", ("right_box",)),
        ("move the brown box", ("left_box",)),
        ("grasp the blue block", ("blue_cube",)),
    ])
    + _cases("paraphrase", [
        ("get good at handling the crimson brick", ("red_cube",)),
        ("I want the robot to practise with the navy cube", ("blue_cube",)),
        ("focus on the emerald block", ("green_cube",)),
        ("figure out how to raise the scarlet cuboid", ("red_cube",)),
        ("spend your time on the azure thing", ("blue_cube",)),
        ("explore what the lime coloured toy can do", ("green_cube",)),
        ("become skilled at moving the wooden container", ("left_box",)),
        ("learn how the silver bin behaves", ("right_box",)),
        ("tinker with all the blocks", CUBES),
        ("learn what can be done with the two trays", BOXES),
        ("the one coloured like the sky is what matters", ("blue_cube",)),
        ("work with the cube that has the colour of grass", ("green_cube",)),
        ("learn to carry the tomato-coloured cube", ("red_cube",)),
        ("interact with every item on the table", ALL),
    ])
    + _cases("multi", [
        ("learn to stack the green cube on the blue one", ("green_cube", "blue_cube")),
        ("use the red and blue cubes", ("red_cube", "blue_cube")),
        ("anything but the red cube", ("green_cube", "blue_cube", *BOXES)),
        ("put the red cube into the left box", ("red_cube", "left_box")),
        ("play with all the cubes except the green one", ("red_cube", "blue_cube")),
        ("everything except the boxes", CUBES),
        ("learn to push the blue block and the red block", ("red_cube", "blue_cube")),
        ("stack the cubes but leave the blue cube alone", ("red_cube", "green_cube")),
        ("put the green cube in the right box", ("green_cube", "right_box")),
        ("learn to manipulate red and green objects", ("red_cube", "green_cube")),
        ("not the boxes, only the red and the green cube", ("red_cube", "green_cube")),
        ("play with everything apart from the blue cube and the grey box", ("red_cube", "green_cube", "left_box")),
        ("move the blue cube from the left box to the right box", ("blue_cube", *BOXES)),
        ("all cubes, no boxes, and not the red one", ("green_cube", "blue_cube")),
    ])
)


def select(per_kind: int = 0) -> list[Case]:
    """All cases, or the first ``per_kind`` of each kind (a quick run keeps every kind)."""
    if per_kind <= 0:
        return list(CASES)
    return [c for kind in KINDS for c in [c for c in CASES if c.kind == kind][:per_kind]]
