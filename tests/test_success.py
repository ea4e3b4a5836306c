"""Every success and label function at and around its threshold."""

from __future__ import annotations

import numpy as np
import pytest
from poel_task_tabletop import success
from poel_task_tabletop import thresholds as T
from poel_task_tabletop.goals import goal_suite
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.state import ObjectPose, SimState

EPS = 1e-6


def _state(ee=(0.0, 0.0, 0.5), joints=None, **objects) -> SimState:
    poses = {c.name: ObjectPose(np.array(c.position, dtype=float)) for c in DEFAULT_SCENE.cubes}
    for name, pos in objects.items():
        poses[name] = ObjectPose(np.array(pos, dtype=float))
    q = np.array(DEFAULT_SCENE.robot.home if joints is None else joints, dtype=float)
    return SimState(q, 0.0, np.array(ee, dtype=float), poses)


def _at(distance: float, centre, axis=(1.0, 0.0, 0.0)) -> np.ndarray:
    return np.array(centre) + distance * np.array(axis) / np.linalg.norm(axis)


BLUE = np.array(DEFAULT_SCENE.cube("blue_cube").position)


@pytest.mark.parametrize("delta,expected", [(-EPS, True), (0.0, True), (EPS, False)])
def test_proximity_label(delta, expected):
    s = _state(ee=_at(T.PROXIMITY_RADIUS + delta, BLUE, (1, 1, 1)))
    assert success.proximity_label(s, "blue_cube") is expected


@pytest.mark.parametrize("delta,expected", [(-EPS, False), (0.0, True), (EPS, True)])
def test_lifting_label(delta, expected):
    z0 = BLUE[2]
    s = _state(blue_cube=BLUE + np.array([0.0, 0.0, T.LIFT_HEIGHT + delta]))
    assert success.lifting_label(s, "blue_cube", z0) is expected


def test_lifting_needs_height_not_displacement():
    s = _state(blue_cube=BLUE + np.array([0.3, 0.0, 0.0]))
    assert not success.lifting_label(s, "blue_cube", BLUE[2])


@pytest.mark.parametrize("delta,expected", [(-EPS, True), (0.0, True), (EPS, False)])
def test_reach_success(delta, expected):
    s = _state(ee=_at(T.REACH_RADIUS + delta, BLUE, (0, 1, 1)))
    assert success.reach_success(s, "blue_cube") is expected


@pytest.mark.parametrize("delta,expected", [(-EPS, True), (0.0, True), (EPS, False)])
def test_push_success(delta, expected):
    target = np.array([0.7, -0.15])
    cube = np.array([0.7 + T.PUSH_RADIUS + delta, -0.15, 0.025])
    assert success.push_success(_state(blue_cube=cube), "blue_cube", target) is expected


def test_push_ignores_height():
    target = np.array([0.7, -0.15])
    assert success.push_success(_state(blue_cube=[0.7, -0.15, 0.3]), "blue_cube", target)


@pytest.mark.parametrize("delta,expected", [(-EPS, True), (0.0, True), (EPS, False)])
@pytest.mark.parametrize("joint", [0, 1, 3, 5])
def test_posture_success_per_free_joint(joint, delta, expected):
    target = np.array(DEFAULT_SCENE.robot.home)
    q = target.copy()
    q[joint] += T.POSTURE_TOLERANCE + delta
    assert success.posture_success(_state(joints=q), target) is expected


def test_posture_ignores_fixed_joints():
    target = np.array(DEFAULT_SCENE.robot.home)
    q = target.copy()
    q[2] += 1.0
    assert success.posture_success(_state(joints=q), target)


BOX = DEFAULT_SCENE.box("left_box")


@pytest.mark.parametrize("axis", [0, 1])
@pytest.mark.parametrize("delta,expected", [(-EPS, True), (0.0, True), (EPS, False)])
def test_inside_box_footprint(axis, delta, expected):
    p = np.array(BOX.position, dtype=float) + np.array([0, 0, 0.03])
    p[axis] += BOX.inner[axis] / 2 - T.BOX_INSIDE_MARGIN + delta
    assert success.inside_box(p, BOX) is expected


@pytest.mark.parametrize("delta,expected", [(-EPS, True), (0.0, True), (EPS, False)])
def test_inside_box_height(delta, expected):
    p = np.array(BOX.position, dtype=float) + np.array([0, 0, T.BOX_INSIDE_MAX_HEIGHT + delta])
    assert success.inside_box(p, BOX) is expected


def test_place_success_needs_the_right_box():
    inside_left = np.array(BOX.position) + np.array([0, 0, 0.035])
    s = _state(green_cube=inside_left)
    assert success.place_success(s, "green_cube", "left_box")
    assert not success.place_success(s, "green_cube", "right_box")
    assert not success.place_success(s, "blue_cube", "left_box")


def test_labels_for_all_objects():
    s = _state(ee=BLUE + np.array([0, 0, 0.05]))
    heights = {c.name: c.position[2] for c in DEFAULT_SCENE.cubes}
    labels = success.labels(s, heights)
    assert labels["blue_cube"] == {"proximity": True, "lifting": False}
    assert labels["red_cube"]["proximity"] is False


def test_goal_success_dispatches_on_category():
    for goal in goal_suite():
        target = goal.target_state()
        assert goal.success(target), goal.name
