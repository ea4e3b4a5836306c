"""The Gymnasium contract: every simulator passes check_env and offers the same spaces and info."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import poel_core  # noqa: F401  (registers poel/Tabletop-v0)
from poel_core.env import TabletopEnv


@pytest.mark.parametrize("obs_mode", ["pixels", "state"])
def test_check_env(sim_name, obs_mode):
    env = gym.make("poel/Tabletop-v0", sim=sim_name, obs_mode=obs_mode, render_mode="rgb_array")
    try:
        check_env(env.unwrapped)
    finally:
        env.close()


@pytest.mark.parametrize("obs_mode", ["pixels", "state"])
def test_same_spaces_and_info(pair, obs_mode):
    envs = [TabletopEnv(sim, obs_mode=obs_mode) for _, sim in pair]
    assert envs[0].action_space == envs[1].action_space
    assert envs[0].observation_space == envs[1].observation_space
    (oa, ia), (ob, ib) = (e.reset(seed=0) for e in envs)
    assert oa.keys() == ob.keys() and set(ia) == set(ib)
    assert ia["labels"] == ib["labels"]
    assert set(ia["object_positions"]) == set(ib["object_positions"])
    assert np.allclose(oa["proprio"], ob["proprio"], atol=1e-3)
    step_a, step_b = (e.step(np.zeros(5, dtype=np.float32)) for e in envs)
    assert set(step_a[4]) == set(step_b[4]) and step_a[1:4] == step_b[1:4]


@pytest.mark.parametrize("obj", ["red_cube", "green_cube", "blue_cube"])
def test_near_object_starts_agree(pair, obj):
    """The near start is drawn by the core from the seed, so both simulators start in the same pose."""
    envs = [TabletopEnv(sim, obs_mode="state") for _, sim in pair]
    (_, ia), (_, ib) = (e.reset(seed=11, options={"init": "near", "object": obj}) for e in envs)
    assert np.allclose(ia["state"]["joints"], ib["state"]["joints"], atol=1e-6)
    assert np.allclose(ia["ee_position"], ib["ee_position"], atol=0.01)
    assert ia["labels"][obj]["proximity"] and ib["labels"][obj]["proximity"]
