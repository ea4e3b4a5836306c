"""``Goal.distance``: zero or below threshold where the goal is met, and the evaluation records it."""

from __future__ import annotations

import numpy as np
import pytest
from poel_task_tabletop import thresholds as T
from poel_task_tabletop.goals import goal_suite
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.state import ObjectPose, SimState

GOALS = {g.name: g for g in goal_suite(DEFAULT_SCENE)}


def _moved(state: SimState, name: str, offset) -> SimState:
    objects = dict(state.objects)
    objects[name] = ObjectPose(np.asarray(state.position(name)) + np.asarray(offset, dtype=float))
    return SimState(state.joints, state.gripper, state.ee_position, objects)


@pytest.mark.parametrize("name", list(GOALS))
def test_every_goal_is_met_at_its_target_state_with_a_small_distance(name):
    goal = GOALS[name]
    state = goal.target_state(DEFAULT_SCENE)
    assert goal.success(state, DEFAULT_SCENE)
    limit = {"posture": 1e-9, "reaching": T.REACH_RADIUS, "pushing": 1e-9, "pick_place": 1e-9}[goal.category]
    assert 0.0 <= goal.distance(state, DEFAULT_SCENE) <= limit


@pytest.mark.parametrize(("name", "threshold"), [("reach_blue", T.REACH_RADIUS), ("push_blue_0", T.PUSH_RADIUS)])
def test_distance_crosses_the_success_threshold_where_success_does(name, threshold):
    goal = GOALS[name]
    target = goal.target_state(DEFAULT_SCENE)
    for d in (0.5 * threshold, 0.99 * threshold, 1.01 * threshold, 3 * threshold):
        # reaching: move the cube away from the end effector; pushing: move the cube off its target
        base = target if goal.category == "pushing" else SimState(target.joints, target.gripper,
                                                                  target.position(goal.object), target.objects)
        state = _moved(base, goal.object, (d, 0.0, 0.0))
        assert goal.distance(state, DEFAULT_SCENE) == pytest.approx(d)
        assert goal.success(state, DEFAULT_SCENE) is (d <= threshold)


def test_posture_distance_is_the_largest_free_joint_error():
    goal = GOALS["posture_left"]
    target = goal.target_state(DEFAULT_SCENE)
    joints = np.array(target.joints)
    free = list(DEFAULT_SCENE.robot.free_joints)
    joints[free[0]] += 0.3
    joints[free[-1]] -= 0.1
    state = SimState(joints, target.gripper, target.ee_position, target.objects)
    assert goal.distance(state, DEFAULT_SCENE) == pytest.approx(0.3)
    assert not goal.success(state, DEFAULT_SCENE)


def test_evaluation_records_final_distances_beside_success(tmp_path):
    from poel_trainer.run.loop import RunOptions, evaluate_run, run

    logdir = tmp_path / "run"
    run(RunOptions(sim="pybullet", agent="lexa", preset="smoke", steps=60, logdir=str(logdir), progress=False,
                   overrides=['run.eval_goals=["posture_home","reach_blue","push_blue_0"]']))
    result = evaluate_run(logdir, episodes=1)
    assert set(result["distances"]) == {"posture_home", "reach_blue", "push_blue_0"}
    assert all(v >= 0 for v in result["distances"].values())
    # a success is a distance under its threshold, so the two never disagree
    assert (result["goals"]["reach_blue"] == 1.0) is (result["distances"]["reach_blue"] <= T.REACH_RADIUS)
    assert set(result["category_distances"]) == {"posture", "reaching", "reaching/blue", "pushing", "pushing/blue"}
    for name, final in result["distances"].items():
        # the closest on the way is at most the start and the end
        closest = result["closest_distances"][name]
        assert closest <= final + 1e-9 and closest <= result["start_distances"][name] + 1e-9
    # every episode starts at home, where the arm is in posture_home: its start distance is (nearly) zero
    assert result["start_distances"]["posture_home"] < 0.05
    # the arm's error is recorded for every goal, and for a posture goal it is the goal's distance
    assert set(result["arm_distances"]) == set(result["distances"])
    assert result["arm_distances"]["posture_home"] == pytest.approx(result["distances"]["posture_home"])
    # the goal cube's largest move, for the goals that have a cube
    assert set(result["cube_moves"]) == {"reach_blue", "push_blue_0"}
    assert all(v >= 0 for v in result["cube_moves"].values())
    assert set(result["category_cube_moves"]) == {"reaching", "reaching/blue", "pushing", "pushing/blue"}


def test_largest_move_is_the_farthest_the_cube_got_from_its_start():
    from poel_trainer.run.evaluate import largest_move

    start = GOALS["reach_blue"].target_state(DEFAULT_SCENE)
    path = [start, _moved(start, "blue_cube", (0.03, 0.0, 0.0)), _moved(start, "blue_cube", (0.0, 0.04, 0.0)),
            _moved(start, "blue_cube", (0.01, 0.0, 0.0))]
    assert largest_move(path, "blue_cube") == pytest.approx(0.04)  # the farthest, not the final 0.01
    assert largest_move(path, "green_cube") == 0.0  # the other cubes stayed
