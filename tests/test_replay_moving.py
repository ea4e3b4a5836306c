"""``replay.moving``: a share of each batch drawn around the steps in which an object moved."""

from __future__ import annotations

import numpy as np
import pytest
from poel_trainer.run.config import resolve_config
from poel_trainer.run.replay import Replay, motion_steps

from poel_core.errors import ConfigError, PoelError


def _episode(replay: Replay, n: int, moves: tuple[int, ...] = (), tag: float = 0.0) -> None:
    """An n-step episode whose one cube jumps 5 cm at each step in ``moves``; proprio[0] = tag + t."""
    x = 0.0
    for t in range(n):
        x += 0.05 if t in moves else 0.0
        replay.add({"proprio": np.full(8, tag + t, np.float32), "is_first": np.bool_(t == 0),
                    "object_positions": np.array([[x, 0.0, 0.02]], np.float32)})
    replay.end_episode()


def test_motion_steps_are_the_steps_an_object_moved_at():
    replay = Replay(None, capacity=1000)
    _episode(replay, 20, moves=(7, 13))
    assert motion_steps(replay.episodes[0]).tolist() == [7, 13]


def test_moving_windows_hold_the_move_and_the_step_before_it():
    replay = Replay(None, capacity=10_000)
    for e in range(30):  # one episode in thirty has a move
        _episode(replay, 40, moves=(25,) if e == 17 else (), tag=1000.0 * e)
    rng = np.random.default_rng(0)
    batch = replay.sample(32, 8, rng, moving=0.25)
    first = batch["proprio"][:, 0, 0]  # the window's first step, tagged by episode
    holds = (first // 1000 == 17) & (first % 1000 <= 24) & (first % 1000 + 7 >= 25)
    assert holds[:8].all()  # round(32 * 0.25) windows hold step 25 and step 24
    assert np.all(np.diff(batch["proprio"][..., 0], axis=1) == 1.0)  # still consecutive steps of one episode
    uniform = replay.sample(32, 8, np.random.default_rng(0))
    assert ((uniform["proprio"][:, 0, 0] // 1000) == 17).mean() < 0.25


def test_moving_zero_draws_the_same_windows_as_uniform_sampling():
    replay = Replay(None, capacity=10_000)
    for e in range(5):
        _episode(replay, 30, moves=(10,), tag=100.0 * e)
    a = replay.sample(16, 6, np.random.default_rng(3))
    b = replay.sample(16, 6, np.random.default_rng(3), moving=0.0)
    np.testing.assert_array_equal(a["proprio"], b["proprio"])


def test_without_any_move_every_window_is_uniform():
    replay = Replay(None, capacity=10_000)
    for e in range(3):
        _episode(replay, 30, tag=100.0 * e)
    assert replay.sample(16, 6, np.random.default_rng(0), moving=0.5)["proprio"].shape == (16, 6, 8)


def test_a_moving_share_outside_0_1_is_refused_with_the_fix():
    replay = Replay(None, capacity=1000)
    _episode(replay, 20, moves=(5,))
    with pytest.raises(PoelError, match="replay.moving"):
        replay.sample(4, 5, np.random.default_rng(0), moving=1.5)
    with pytest.raises(ConfigError, match=r"replay.moving=0.25"):
        resolve_config("lexa", "cpu", ["replay.moving=-0.1"])


def test_a_run_recorded_before_a_key_existed_gains_it_at_its_default():
    from poel_trainer.run.config import with_added_keys

    cfg = resolve_config("lexa", "cpu")
    del cfg["replay"]["moving"]
    del cfg["replay"]["batch"]  # presets differ in it: not added back
    filled = with_added_keys("lexa", cfg)
    assert filled["replay"]["moving"] == 0.0 and "batch" not in filled["replay"]
    assert "moving" not in cfg["replay"]  # a copy
