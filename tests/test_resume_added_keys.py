"""A key added to a preset after a run was recorded: resuming at its default works, at another value is refused."""

from __future__ import annotations

import json

import pytest
from poel_trainer.launch import LaunchSpec, launch

from poel_core.errors import ConfigError

SCALE_KEYS = ("reward_scale", "reward_scale_decay", "reward_scale_floor")


def spec(logdir, steps: int, *overrides: str, resume: bool = False) -> LaunchSpec:
    return LaunchSpec(sim="pybullet", agent="lexa", preset="smoke", method="lexa", steps=steps, logdir=str(logdir),
                      overrides=list(overrides), resume=resume, progress=False)


def test_a_run_recorded_before_a_key_existed_resumes_at_its_default(tmp_path):
    run = tmp_path / "run"
    launch(spec(run, 40), log=lambda s: None)
    meta = json.loads((run / "run.json").read_text())
    for key in SCALE_KEYS:  # as a run.json written before the explorer's reward scale existed
        del meta["config"]["agent"]["explorer"][key]
    (run / "run.json").write_text(json.dumps(meta))

    with pytest.raises(ConfigError, match="different configuration: config.agent.explorer.reward_scale:"):
        launch(spec(run, 60, "agent.explorer.reward_scale=std", resume=True), log=lambda s: None)
    launch(spec(run, 60, resume=True), log=lambda s: None)
    resumed = json.loads((run / "run.json").read_text())
    assert resumed["config"]["agent"]["explorer"]["reward_scale"] == "none"  # run.json describes the run again
    assert json.loads((run / "complete.json").read_text())["step"] == 60
