"""poel/Tabletop-v0 on MuJoCo: ground truth in info, starts, scripted goals (the kit runs check_env)."""

from __future__ import annotations

import numpy as np
import pytest
from poel_task_tabletop import thresholds as T
from poel_task_tabletop.env import TabletopEnv
from poel_task_tabletop.goals import get_goal, goal_suite
from poel_task_tabletop.scene import DEFAULT_SCENE
from poel_task_tabletop.scripted import attempt

from poel_core.state import SimState


@pytest.fixture(scope="module")
def env():
    e = TabletopEnv("mujoco", obs_mode="state")
    yield e
    e.close()


def test_info_carries_ground_truth(env):
    _, info = env.reset(seed=0)
    state = SimState.from_dict(info["state"])
    assert np.allclose(state.joints, DEFAULT_SCENE.robot.home, atol=1e-9)
    for obj in DEFAULT_SCENE.objects:
        assert obj.name in info["object_positions"]
    assert set(info["labels"]) == {c.name for c in DEFAULT_SCENE.cubes}
    assert np.allclose(info["ee_position"], state.ee_position, atol=1e-6)


def test_rollouts_are_deterministic(env):
    def rollout(seed):
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        for _ in range(20):
            obs, *_ = env.step(rng.uniform(-1, 1, 5).astype(np.float32))
        return obs

    a, b, c = rollout(4), rollout(4), rollout(5)
    assert np.array_equal(a["proprio"], b["proprio"]) and np.array_equal(a["objects"], b["objects"])
    assert not np.array_equal(a["proprio"], c["proprio"])


@pytest.mark.parametrize("obj", ["red_cube", "green_cube", "blue_cube"])
def test_near_object_start(env, obj):
    _, info = env.reset(seed=3, options={"init": "near", "object": obj})
    state = SimState.from_dict(info["state"])
    assert np.linalg.norm(state.ee_position - state.position(obj)) <= T.NEAR_START_RADIUS + 1e-6
    assert info["labels"][obj]["proximity"]


def test_lifting_label_fires_while_carrying(env):
    from poel_task_tabletop.scripted import ScriptedController, plan_for

    goal = get_goal("place_blue_left_box_over")
    env.reset(seed=0)
    state = env.sim.get_state()
    ctrl = ScriptedController(env, plan_for(goal, state, env))
    ctrl.start(state)
    lifted = 0
    while not ctrl.done:
        _, _, _, _, info = env.step(ctrl.act(state))
        state = SimState.from_dict(info["state"])
        lifted += info["labels"]["blue_cube"]["lifting"]
    assert lifted >= 10 and goal.success(state)


@pytest.mark.parametrize("name", ["posture_twisted", "reach_green", "push_blue_2", "place_green_right_box_home"])
def test_one_scripted_goal_per_category(env, name):
    result = attempt(env, get_goal(name))
    assert result.success and result.plan_steps < env.episode_length


def test_scripted_controller_reaches_at_least_22_goals(env):
    """All 24 take about 5 s on MuJoCo, so the whole suite runs in the fast tests."""
    failed = [g.name for g in goal_suite() if not attempt(env, g).success]
    assert len(failed) <= 2, f"failed: {failed}"
