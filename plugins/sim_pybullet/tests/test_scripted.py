"""The scripted ground-truth controller on PyBullet: one goal per category fast, all 24 in the slow suite."""

from __future__ import annotations

import numpy as np
import pytest
from poel_task_tabletop import success
from poel_task_tabletop.env import TabletopEnv
from poel_task_tabletop.goals import get_goal, goal_suite
from poel_task_tabletop.scripted import attempt


@pytest.fixture(scope="module")
def env():
    e = TabletopEnv("pybullet", obs_mode="state")
    yield e
    e.close()


@pytest.mark.parametrize("name", ["posture_twisted", "reach_blue", "push_green_2", "place_blue_left_box_home"])
def test_one_goal_per_category(env, name):
    goal = get_goal(name)
    result = attempt(env, goal)
    assert result.success, f"{name}: final state does not achieve the goal"
    assert result.plan_steps < env.episode_length


def test_grasped_cube_is_lifted_and_held(env):
    """Mid-carry, the cube is lifted (the purpose label fires) and stays between the fingers."""
    from poel_task_tabletop.scripted import ScriptedController, plan_for

    from poel_core.state import SimState

    goal = get_goal("place_green_right_box_over")
    env.reset(seed=0)
    state = env.sim.get_state()
    ctrl = ScriptedController(env, plan_for(goal, state, env))
    ctrl.start(state)
    lifted_steps = 0
    for _ in range(env.episode_length):
        _, _, _, _, info = env.step(ctrl.act(state))
        state = SimState.from_dict(info["state"])
        if info["labels"]["green_cube"]["lifting"]:
            lifted_steps += 1
            assert np.linalg.norm(state.position("green_cube") - state.ee_position) < 0.04
        if ctrl.done:
            break
    assert lifted_steps >= 10
    assert success.place_success(state, "green_cube", "right_box")


def test_failure_is_reported():
    """Cut to 10 steps, the pick-and-place plan cannot finish: the attempt must say so."""
    short = TabletopEnv("pybullet", obs_mode="state", episode_length=10)
    try:
        result = attempt(short, get_goal("place_green_left_box_over"))
        assert not result.success and result.plan_steps == 10
    finally:
        short.close()


@pytest.mark.slow
def test_verify_all_goals(env):
    results = [attempt(env, g) for g in goal_suite()]
    failed = [r.goal for r in results if not r.success]
    assert len(results) == 24 and len(failed) <= 2, f"failed: {failed}"
