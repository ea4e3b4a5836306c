"""``poel goals wander``: random actions from home or a near-cube start, counted in the purpose labels' terms."""

from __future__ import annotations

import json

import pytest
from poel_task_tabletop.env import TabletopEnv
from poel_task_tabletop.wander import wander

from poel_core.cli import main


@pytest.fixture(scope="module", params=["pybullet", "mujoco"])
def env(request):
    e = TabletopEnv(request.param, obs_mode="state", episode_length=20)
    try:
        yield e
    finally:
        e.close()


def test_a_near_start_keeps_the_hand_near_its_cube_more_than_home(env):
    near = wander(env, episodes=4, start="near", cube="blue_cube", seed=1)
    home = wander(env, episodes=4, start="home", seed=1)
    assert near.steps == home.steps == 80 and near.start == "near:blue_cube"
    assert near.near["blue_cube"] > 2 * home.near["blue_cube"]
    # a near start is near one cube only: the others are across the table
    assert near.near["red_cube"] < near.near["blue_cube"] and near.near["green_cube"] < near.near["blue_cube"]
    assert 0.01 < near.hand_step_m < 0.2  # the arm moves at every step, by at most its per-step joint delta
    assert all(0.0 <= v <= 1.0 for v in (*near.near.values(), *near.lifted.values(), *near.moved_episodes.values()))


def test_the_same_seed_gives_the_same_counts(env):
    a = wander(env, episodes=2, start="near", cube="green_cube", seed=3)
    b = wander(env, episodes=2, start="near", cube="green_cube", seed=3)
    assert a == b


def test_cli_table_json_and_bad_input(capsys):
    args = ["goals", "wander", "--start", "near", "--object", "blue_cube", "--episodes", "2", "--length", "10"]
    assert main([*args, "--sim", "pybullet", "--sim", "mujoco", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["sim"] for r in data["results"]] == ["pybullet", "mujoco"]
    assert all(r["steps"] == 20 and set(r["near"]) == {"red_cube", "green_cube", "blue_cube"} for r in data["results"])
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "blue_cube: near" in out and "near:blue_cube" in out
    assert main(["goals", "wander", "--object", "purple_cube", "--start", "near"]) == 2
    assert "choose one of" in capsys.readouterr().err
    assert main(["goals", "wander", "--object", "blue_cube"]) == 2  # a cube without a near start
    assert "--start near" in capsys.readouterr().err
    assert main(["goals", "wander", "--episodes", "0"]) == 2
