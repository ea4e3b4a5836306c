"""``run.keep_every``: checkpoints at multiples of it survive the pruning that keeps the newest ``keep_checkpoints``."""

from __future__ import annotations

import pytest
from poel_trainer.run import checkpoint
from poel_trainer.run.config import resolve_config

from poel_core.errors import ConfigError


def _steps(root):
    return [int(p.name[len(checkpoint.PREFIX):]) for p in checkpoint.list_checkpoints(root)]


@pytest.mark.parametrize(("keep_every", "kept"), [(0, [8000, 10000]), (4000, [4000, 8000, 10000])])
def test_pruning_keeps_the_newest_and_the_multiples(tmp_path, keep_every, kept):
    for step in range(2000, 10001, 2000):
        checkpoint.save(tmp_path, step, {"x": step}, keep=2, keep_every=keep_every)
    assert _steps(tmp_path) == kept
    assert checkpoint.load(checkpoint.list_checkpoints(tmp_path)[0])[1]["x"] == kept[0]


def test_keep_every_is_a_run_key_and_must_not_be_negative():
    assert resolve_config("lexa", "cpu", [])["run"]["keep_every"] == 0
    assert resolve_config("lexa", "cpu", ["run.keep_every=10000"])["run"]["keep_every"] == 10000
    with pytest.raises(ConfigError, match="run.keep_every must not be negative"):
        resolve_config("lexa", "cpu", ["run.keep_every=-1"])
