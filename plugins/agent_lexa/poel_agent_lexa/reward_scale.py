"""The explorer's reward terms on a common scale (``agent.explorer.reward_scale``).

The explorer's reward is a weighted sum of terms whose units differ: ensemble
disagreement is a log-std around -3 whose spread over imagined states is
about 1, the purpose terms are 0/1 events that fire on a few percent of the
states. With equal weights the term with the larger spread decides where the
explorer goes, whatever the weights were meant to say (docs/results.md
measures this on the 100,000-step grid). ``std`` divides each term by a
running estimate of its own standard deviation over the imagined states, so a
weight says how much one standard deviation of that term is worth.

The estimate is an exponential moving average over updates (``decay``) of the
per-update standard deviation, started at the first update's value (no bias
towards 0), and never below ``floor``: a term that has barely fired (one 1
among thousands of 0s has a standard deviation of a few hundredths) is
amplified at most ``1 / floor`` times instead of without bound.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch

from poel_core.errors import ConfigError

MODES = ("none", "std")


class TermScales:
    """Running per-term standard deviations, and the terms divided by them."""

    def __init__(self, names: list[str], mode: str = "none", decay: float = 0.99, floor: float = 0.1) -> None:
        if mode not in MODES:
            raise ConfigError(f"agent.explorer.reward_scale {mode!r} is not valid",
                              f"choose one of: {', '.join(MODES)}")
        if not 0.0 <= decay < 1.0:
            raise ConfigError(f"agent.explorer.reward_scale_decay must be in [0, 1), got {decay!r}",
                              "set agent.explorer.reward_scale_decay=0.99, say")
        if not floor > 0.0:
            raise ConfigError(f"agent.explorer.reward_scale_floor must be positive, got {floor!r}",
                              "set agent.explorer.reward_scale_floor=0.1, say")
        self.mode, self.decay, self.floor = mode, float(decay), float(floor)
        self.std: dict[str, float | None] = {name: None for name in names}

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> TermScales:
        """From the explorer's section: ``reward_scale``, ``reward_scale_decay``, ``reward_scale_floor``."""
        return cls(list(cfg["rewards"]), str(cfg.get("reward_scale", "none")),
                   float(cfg.get("reward_scale_decay", 0.99)), float(cfg.get("reward_scale_floor", 0.1)))

    def apply(self, values: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Each term (H, N) divided by its running scale; the running scales take this update's spread.

        Call once per update: the estimate moves on every call. The scale is
        a detached number, so each term's gradient keeps its direction.
        """
        if self.mode == "none":
            return dict(values)
        stds = torch.stack([v.detach().float().std() for v in values.values()]).tolist()  # one copy out
        out = {}
        for (name, value), std in zip(values.items(), stds, strict=True):
            old = self.std.get(name)
            new = std if old is None else self.decay * old + (1.0 - self.decay) * std
            self.std[name] = new
            out[name] = value / max(new, self.floor)
        return out

    def metrics(self) -> dict[str, float]:
        """``scale/<term>``: the divisor each term had at the last update (only with a scale)."""
        if self.mode == "none":
            return {}
        return {f"scale/{name}": max(std, self.floor) for name, std in self.std.items() if std is not None}

    def state_dict(self) -> dict[str, Any]:
        return {"std": dict(self.std)}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.std.update({k: (None if v is None else float(v)) for k, v in state["std"].items() if k in self.std})
