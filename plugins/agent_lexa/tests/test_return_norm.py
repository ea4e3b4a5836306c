"""``return_norm: percentile``: the actor's returns on the scale of their spread, saved in checkpoints."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from poel_agent_lexa.behavior import ReturnScale
from poel_trainer.run import checkpoint as ckpt

from poel_core.errors import ConfigError
from poel_core.reward import RewardContext

from .test_lexa import NAMES, STATE, smoke_agent, state_batch


def test_the_divisor_is_the_running_spread_of_the_returns_and_never_below_the_limit():
    scale = ReturnScale("percentile", decay=0.5, limit=1.0, section="achiever")
    wide = torch.linspace(-300.0, 0.0, 2001).reshape(1, -1)  # 5th..95th percentile spread: 270
    assert scale.divisor(wide) == pytest.approx(270.0, rel=1e-3)
    narrow = torch.linspace(-1.0, 1.0, 2001).reshape(1, -1)  # spread 1.8
    assert scale.divisor(narrow) == pytest.approx(0.5 * 270.0 + 0.5 * 1.8, rel=1e-3)  # moves half way
    small = ReturnScale("percentile", decay=0.0, limit=1.0, section="achiever")
    assert small.divisor(0.01 * narrow) == 1.0  # a spread under the limit is not amplified
    assert ReturnScale("none", 0.99, 1.0, "explorer").divisor(wide) == 1.0


@pytest.mark.parametrize(("mode", "decay", "limit", "word"), [("median", 0.99, 1.0, "return_norm "),
                                                                ("percentile", 1.0, 1.0, "return_norm_decay"),
                                                                ("percentile", 0.99, 0.0, "return_norm_limit")])
def test_bad_settings_name_the_key(mode, decay, limit, word):
    with pytest.raises(ConfigError, match=word):
        ReturnScale(mode, decay, limit, "achiever")


def test_an_unknown_norm_is_refused_when_the_agent_is_built():
    with pytest.raises(ConfigError, match="agent.achiever.return_norm 'median'.*percentile"):
        smoke_agent(STATE, 0, "agent.achiever.return_norm=median")


def test_percentile_changes_the_actor_update_logs_its_scale_and_survives_a_checkpoint(tmp_path):
    ctx = RewardContext(object_names=NAMES)
    # a limit under the smoke agent's first spread, so the divisor is the spread itself
    on = ("agent.explorer.return_norm=percentile", "agent.achiever.return_norm=percentile",
          "agent.explorer.return_norm_limit=1e-3", "agent.achiever.return_norm_limit=1e-3")
    agent = smoke_agent(STATE, 0, *on)
    out = agent.update_on(state_batch(), ctx)
    for name in ("explorer", "achiever"):
        assert np.isfinite(out[f"{name}/return_scale"]) and out[f"{name}/return_scale"] >= 1e-3
    plain_agent = smoke_agent(STATE, 0)
    plain = plain_agent.update_on(state_batch(), ctx)
    assert "achiever/return_scale" not in plain
    # same batch, same seed: the world model's step is the same, the achiever's actor loss is divided
    assert out["wm/loss"] == pytest.approx(plain["wm/loss"], rel=1e-6)
    assert out["achiever/actor"] != pytest.approx(plain["achiever/actor"], rel=1e-3)
    path = ckpt.save(tmp_path, 1, {"agent": agent.state_dict()})
    other = smoke_agent(STATE, 1, *on)
    other.load_state_dict(ckpt.load(path)[1]["agent"])
    assert other.achiever.return_scale.spread == agent.achiever.return_scale.spread is not None
    # a checkpoint written without the norm loads into an agent that has it (the spread starts afresh)
    fresh = smoke_agent(STATE, 1, *on)
    state = plain_agent.state_dict()
    state.pop("return_scale")
    fresh.load_state_dict(state)
    assert fresh.achiever.return_scale.spread is None
