"""The goal suite as data: counts, target states, and IK-resolved arm targets."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from poel_task_tabletop import kinematics
from poel_task_tabletop import thresholds as T
from poel_task_tabletop.goals import get_goal, goal_suite
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import ConfigError


def test_suite_counts():
    goals = goal_suite()
    assert len(goals) == 24
    assert Counter(g.category for g in goals) == {"posture": 6, "reaching": 2, "pushing": 8, "pick_place": 8}
    assert len({g.name for g in goals}) == 24


def test_pushing_and_placing_are_four_per_cube():
    goals = goal_suite()
    for cat in ("pushing", "pick_place"):
        per = Counter(g.object for g in goals if g.category == cat)
        assert per == {"green_cube": 4, "blue_cube": 4}
    boxes = Counter((g.object, g.box) for g in goals if g.category == "pick_place")
    assert set(boxes.values()) == {2} and {b for _, b in boxes} == {"left_box", "right_box"}
    reach = {g.object for g in goals if g.category == "reaching"}
    assert reach == {"blue_cube", "green_cube"}


@pytest.mark.parametrize("goal", goal_suite(), ids=lambda g: g.name)
def test_target_state_achieves_its_goal(goal):
    assert goal.success(goal.target_state())


NOT_AT_START = [g for g in goal_suite() if g.name != "posture_home"]


def test_only_the_home_posture_goal_holds_at_start():
    start = goal_suite()[0].target_state()  # home posture, objects at scene positions
    assert [g.name for g in goal_suite() if g.success(start)] == ["posture_home"]


@pytest.mark.parametrize("goal", NOT_AT_START, ids=lambda g: g.name)
def test_initial_scene_does_not_achieve_goal(goal):
    start = goal_suite()[0].target_state()
    assert not goal.success(start)


def test_push_targets_far_enough():
    for g in goal_suite():
        if g.category == "pushing":
            start = np.array(DEFAULT_SCENE.cube(g.object).position[:2])
            assert np.linalg.norm(start - np.array(g.target_xy)) >= T.PUSH_MIN_DISPLACEMENT


def test_fixed_joints_stay_fixed():
    for g in goal_suite():
        assert np.allclose(np.array(g.joints)[list(DEFAULT_SCENE.robot.fixed_joints)], 0.0), g.name


def test_ik_roundtrip_points_down():
    point = np.array([0.55, -0.1, 0.12])
    q = kinematics.inverse(point)
    pos, R = kinematics.forward(q)
    assert np.linalg.norm(pos - point) < 2e-3
    assert R[2, 2] < -0.99


def test_ik_out_of_reach():
    with pytest.raises(ValueError, match="out of the arm's reach"):
        kinematics.inverse(np.array([2.0, 0.0, 0.1]))


def test_unknown_goal_name():
    with pytest.raises(ConfigError, match="unknown goal 'reach_purple'"):
        get_goal("reach_purple")
