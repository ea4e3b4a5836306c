"""The LEXA presets as data: ``paper`` (LEXA's numbers, pixels), ``cpu`` (state, small), ``smoke``.

Every key can be overridden with ``--set agent.model.deter=256`` etc.; the
explorer's reward is ``agent.explorer.rewards`` (term name -> weight), each
term built by name from the ``reward`` plugins with
``agent.explorer.reward_options.<name>``.
"""

from __future__ import annotations

from typing import Any

from poel_core.run.config import base_config, merge

_AC = {"horizon": 15, "gamma": 0.99, "lambda": 0.95, "entropy": 1e-4, "slow_every": 100, "clip": 100.0,
       "actor_units": 400, "actor_layers": 4, "actor_lr": 8e-5, "value_units": 400, "value_layers": 3,
       "value_lr": 8e-5}

PAPER_AGENT: dict[str, Any] = {
    "threads": 2,
    "precision": "fp32",  # fp32 | bf16 (autocast)
    "achieve_every": 2,  # every 2nd training episode is an achiever episode
    "model": {"stoch": 50, "deter": 200, "hidden": 200, "cnn_depth": 32, "embed": 1024, "units": 400, "layers": 4,
              "embed_units": 400, "embed_layers": 3, "kl_balance": 0.8, "kl_free": 1.0, "kl_scale": 1.0,
              "lr": 3e-4, "eps": 1e-5, "clip": 100.0},
    "explorer": _AC | {"rewards": {"disagreement": 1.0},
                       "reward_options": {"disagreement": {"heads": 10, "units": 400, "layers": 4, "lr": 3e-4}}},
    "achiever": _AC | {"reward": "temporal",  # temporal | cosine
                       "distance": {"units": 128, "layers": 4, "lr": 8e-5, "pairs": 256, "negatives": 0.1,
                                    "clip": 100.0}},
}


def _small(units: int, ac_units: int, ens_units: int, heads: int) -> dict[str, Any]:
    ac = {"actor_units": ac_units, "actor_layers": 2, "value_units": ac_units, "value_layers": 2}
    return {
        "model": {"stoch": 16 if units < 100 else 32, "deter": units, "hidden": units, "embed": units,
                  "units": units, "layers": 2, "embed_units": units, "embed_layers": 2},
        "explorer": ac | {"reward_options": {"disagreement": {"heads": heads, "units": ens_units, "layers": 2}}},
        "achiever": ac | {"distance": {"units": 64, "layers": 2, "pairs": 256}},
    }


def _preset(name: str, agent: dict[str, Any]) -> dict[str, Any]:
    cfg = base_config(name)
    cfg["agent"] = agent
    return cfg


PRESETS: dict[str, dict[str, Any]] = {
    "paper": _preset("paper", PAPER_AGENT),
    # 2 CPU cores: state observations, one update every 5 steps of a 50-step episode
    "cpu": _preset("cpu", merge(PAPER_AGENT, _small(128, 128, 128, 5) | {})),
    "smoke": _preset("smoke", merge(PAPER_AGENT, _small(32, 32, 32, 3))),
}
PRESETS["cpu"]["agent"]["explorer"]["actor_lr"] = PRESETS["cpu"]["agent"]["achiever"]["actor_lr"] = 3e-4
PRESETS["cpu"]["agent"]["explorer"]["value_lr"] = PRESETS["cpu"]["agent"]["achiever"]["value_lr"] = 3e-4
PRESETS["cpu"]["agent"]["achiever"]["distance"]["lr"] = 3e-4
