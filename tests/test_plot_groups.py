"""``poel plot`` never pools runs of one method trained with different settings into one group of seeds."""

from __future__ import annotations

import json

import pytest
from poel_trainer.experiment.compare import compare
from poel_trainer.experiment.results import collect
from poel_trainer.run.config import resolve_config

from poel_core.errors import PoelError


def _run(path, seed, overrides=(), drop=()):
    cfg = resolve_config("lexa", "cpu", list(overrides))
    cfg["method"] = {"name": "lexa"}
    for key in drop:  # a run.json written before the key existed
        section, name = key.rsplit(".", 1)
        node = cfg
        for part in section.split("."):
            node = node[part]
        del node[name]
    path.mkdir(parents=True)
    (path / "run.json").write_text(json.dumps({"sim": "pybullet", "agent": "lexa", "seed": seed, "config": cfg}))
    (path / "eval").mkdir()
    (path / "eval" / "step_0000010000.json").write_text(json.dumps(
        {"step": 10000, "episodes": 3, "categories": {"posture": 1.0, "reaching/blue": seed % 2}}))
    (path / "metrics.jsonl").write_text("")
    return path


def test_changed_settings_split_the_group_and_bookkeeping_does_not(tmp_path):
    runs = [_run(tmp_path / "a0", 0), _run(tmp_path / "a1", 1, ["run.keep_every=10000", "agent.threads=2"]),
            _run(tmp_path / "b0", 0, ["agent.achiever.gamma=0.9"]),
            _run(tmp_path / "old", 2, drop=["agent.explorer.reward_scale"])]  # absent = the preset's default
    groups = collect(runs)
    assert sorted(groups) == ["lexa [achiever.gamma=0.95]", "lexa [achiever.gamma=0.9]"]
    assert len(groups["lexa [achiever.gamma=0.95]"]) == 3 and len(groups["lexa [achiever.gamma=0.9]"]) == 1
    assert list(collect(runs[:2])) == ["lexa"]  # one configuration: the plain label
    with pytest.raises(PoelError, match="matches several methods"):
        compare(groups, "lexa")


def test_a_key_set_away_from_its_default_splits_even_when_older_runs_lack_it(tmp_path):
    runs = [_run(tmp_path / "old", 0, drop=["agent.explorer.reward_scale"]),
            _run(tmp_path / "new", 0, ["agent.explorer.reward_scale=std"])]
    assert sorted(collect(runs)) == ['lexa [explorer.reward_scale="none"]', 'lexa [explorer.reward_scale="std"]']
