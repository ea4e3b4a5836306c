"""``poel goals blind``: the straight posture move, and the one push it solves on both backends."""

from __future__ import annotations

import json

import numpy as np
import pytest
from poel_task_tabletop.blind import blind_attempt
from poel_task_tabletop.env import TabletopEnv
from poel_task_tabletop.goals import get_goal

from poel_core.cli import main

GOALS = ("posture_left", "push_blue_1", "push_green_1", "place_blue_left_box_home")


@pytest.fixture(scope="module", params=["pybullet", "mujoco"])
def outcomes(request):
    env = TabletopEnv(request.param, obs_mode="state")
    try:
        yield request.param, {g: blind_attempt(env, get_goal(g)) for g in GOALS}
    finally:
        env.close()


def test_the_move_reaches_a_posture_and_never_places_a_cube(outcomes):
    _, out = outcomes
    assert out["posture_left"].success and out["posture_left"].cube_moved_m is None
    place = out["place_blue_left_box_home"]
    assert not place.success and place.cube_moved_m < 0.01  # never near the cube: nothing grasped


def test_the_mirrored_pushes_differ_on_both_backends(outcomes):
    """The fingers sit off the tool axis: the move sweeps the blue cube onto its target, not the green one."""
    sim, out = outcomes
    blue, green = out["push_blue_1"], out["push_green_1"]
    assert blue.success and blue.cube_moved_m > 0.08, sim
    assert blue.final_to_target_m <= 0.15
    assert not green.success and green.cube_moved_m < 0.02, sim
    assert np.isclose(green.final_to_target_m, 0.23, atol=0.02)


def test_cli_json_and_a_bad_goal(capsys):
    assert main(["goals", "blind", "--goal", "push_blue_1", "--goal", "reach_green", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [g["goal"] for g in data["goals"]] == ["push_blue_1", "reach_green"]
    assert data["solved_blind"] == ["push_blue_1"]  # reaching is not counted as a shortcut
    assert main(["goals", "blind", "--goal", "push_purple_9"]) == 2
    assert "poel goals list" in capsys.readouterr().err
