"""Gymnasium 1.x conventions on every simulator: the registered episode length, and ``make_vec`` sync and async.

gymnasium 1.x no longer loads plugin entry points, so the id carries the
module that registers it: ``gymnasium.make("poel_core:poel/Tabletop-v0")``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from poel_core.env import TabletopEnv
from poel_core.registry import get_registry
from poel_core.scene import DEFAULT_SCENE

ENV_ID = "poel_core:poel/Tabletop-v0"  # the module prefix imports the registration
SHORT = 4  # episode length of the vector tests: autoreset is reached in a few steps
SIMULATORS = get_registry().names("simulator")  # every installed simulator (pybullet, mujoco here)


@pytest.fixture(params=SIMULATORS)
def sim_name(request):
    return request.param


def test_both_simulators_are_covered():
    assert {"pybullet", "mujoco"} <= set(SIMULATORS)


def test_spec_carries_the_episode_length(sim_name):
    env = gym.make(ENV_ID, sim=sim_name, obs_mode="state")
    try:
        assert env.spec.max_episode_steps == DEFAULT_SCENE.episode_length == env.unwrapped.episode_length
        assert isinstance(env.unwrapped, TabletopEnv)
    finally:
        env.close()


def test_time_limit_and_env_truncate_on_the_same_step(sim_name):
    env = gym.make(ENV_ID, sim=sim_name, obs_mode="state", episode_length=SHORT, max_episode_steps=SHORT)
    try:
        assert env.spec.max_episode_steps == SHORT
        env.reset(seed=0)
        flags = [env.step(np.zeros(5, np.float32))[3] for _ in range(SHORT)]
        assert flags == [False] * (SHORT - 1) + [True]
    finally:
        env.close()


def _rollout(sim: str, mode: str, actions: np.ndarray) -> tuple[list[dict[str, np.ndarray]], np.ndarray]:
    """Observations and truncation flags of a 2-env vector env over ``actions`` (steps, 2, 5)."""
    env = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode=mode, sim=sim, obs_mode="state",
                       episode_length=SHORT, max_episode_steps=SHORT)
    try:
        assert env.num_envs == 2 and env.action_space.shape == (2, 5)
        obs, info = env.reset(seed=[3, 4])
        assert obs["proprio"].shape == (2, 8) and obs["objects"].shape == (2, 3, 7)
        assert info["labels"] is not None  # the env's info dicts come through the vector env
        observations, truncated = [obs], []
        for a in actions:
            obs, reward, terminated, trunc, info = env.step(a)
            assert reward.shape == (2,) and not terminated.any()
            observations.append(obs)
            truncated.append(trunc)
        return observations, np.array(truncated)
    finally:
        env.close()


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec(sim_name, mode):
    """Each sub-env moves with its own actions, truncates at the episode length, autoresets, and matches
    the single env stepped by hand (so vectorising changes nothing)."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (SHORT + 2, 2, 5)).astype(np.float32)
    observations, truncated = _rollout(sim_name, mode, actions)
    assert truncated[SHORT - 1].all() and not truncated[: SHORT - 1].any()
    assert not np.allclose(observations[SHORT - 1]["proprio"][0], observations[SHORT - 1]["proprio"][1])
    # gymnasium's next-step autoreset: the step after truncation returns the first observation of a new episode
    home = observations[0]["proprio"]
    assert np.allclose(observations[SHORT + 1]["proprio"], home, atol=1e-4)
    single = TabletopEnv(sim_name, obs_mode="state", episode_length=SHORT)
    try:
        obs, _ = single.reset(seed=4)
        for a in actions[: SHORT - 1]:
            obs, *_ = single.step(a[1])
        assert np.allclose(obs["proprio"], observations[SHORT - 1]["proprio"][1], atol=1e-5)
    finally:
        single.close()
