"""The achiever's imagined goal episodes: the decoded distance and the scripted replay on a real scene."""

import numpy as np
import pytest
import torch
from poel_agent_lexa.agent import LexaAgent
from poel_agent_lexa.goal_imagination import decoded_distance, goal_episode, scripted_episode
from poel_agent_lexa.world_model import state_vector
from poel_task_tabletop import thresholds
from poel_trainer.run.config import resolve_config
from poel_trainer.run.evaluate import goal_observation
from poel_trainer.run.loop import make_env

from poel_core.agent import EnvSpec
from poel_core.state import SimState
from poel_core.task import DEFAULT_TASK, get_task


@pytest.fixture(scope="module")
def env():
    e = make_env("pybullet", resolve_config("lexa", "cpu", []))  # 50-step episodes, state observations
    yield e
    e.close()


@pytest.fixture(scope="module")
def agent(env):
    return LexaAgent(EnvSpec.from_env(env), resolve_config("lexa", "smoke", ["agent.achiever.reward=observation"]))


def _goals(env, category):
    return [g for g in get_task(DEFAULT_TASK).goals(env.scene) if g.category == category]


@pytest.mark.parametrize("category", ["reaching", "pushing", "pick_place"])
def test_decoded_distance_is_the_goals_distance_on_the_true_state_vector(env, category):
    names = EnvSpec.from_env(env).object_names
    for goal in _goals(env, category):
        obs, info = env.reset(options={"init": "state", "state": goal.target_state(env.scene)})
        vec = state_vector({k: torch.as_tensor(np.asarray(v)).float() for k, v in obs.items()}).numpy()
        truth = goal.distance(SimState.from_dict(info["state"]), env.scene)
        assert decoded_distance(goal, vec, names, env.scene) == pytest.approx(truth, abs=1e-4)


def test_scripted_actions_achieve_the_push_in_the_world(env, agent):
    """The replayed actions are the ones that succeed, so a model that fails on them cannot imagine the push."""
    for goal in _goals(env, "pushing")[:2]:
        row = scripted_episode(agent, env, goal)
        assert row["scripted_real_final_m"] <= thresholds.PUSH_RADIUS
        assert np.isfinite(row["scripted_imagined_final_m"]) and row["scripted_imagined_ee_error_m"] >= 0
        assert row["scripted_imagined_ee_error_horizon_m"] >= 0


def test_goal_episode_scores_the_real_and_the_imagined_episode(env, agent):
    goal = _goals(env, "pushing")[0]
    torch.manual_seed(0)
    row = goal_episode(agent, env, goal, goal_observation(env, goal))
    assert row["real_start_m"] >= thresholds.PUSH_MIN_DISPLACEMENT  # no pushing goal is met at the start
    assert row["success"] in (0.0, 1.0) and (row["success"] == 1.0) == (row["real_final_m"] <= thresholds.PUSH_RADIUS)
    for key in ("imagined_start_m", "imagined_final_m", "imagined_min_m", "tracked_final_m"):
        assert np.isfinite(row[key]) and row[key] >= 0
    assert row["imagined_min_m"] <= min(row["imagined_start_m"], row["imagined_final_m"])
    assert 0 <= row["real_closest_hand_m"] < 1.0 and 0 <= row["imagined_closest_hand_m"]


def test_the_probes_torch_free_slices_match_the_world_models_layout(env):
    """probe.py writes the state vector's layout out (the CLI loads it without torch): it must not drift."""
    from poel_agent_lexa import probe
    from poel_agent_lexa.world_model import OBJECT_WIDTH, PROPRIO

    assert (probe.CUBE_BASE, probe.CUBE_WIDTH) == (PROPRIO, OBJECT_WIDTH)
    obs, info = env.reset(seed=0)
    vec = state_vector({k: torch.as_tensor(np.asarray(v)).float() for k, v in obs.items()}).numpy()
    state = SimState.from_dict(info["state"])
    assert vec[probe.EE] == pytest.approx(state.ee_position, abs=1e-5)
    names = EnvSpec.from_env(env).object_names
    for i, name in enumerate(names):
        assert vec[probe._cube_position(i)] == pytest.approx(state.objects[name].position, abs=1e-5)
