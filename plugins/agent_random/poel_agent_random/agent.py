"""Uniform random actions: the baseline every learning curve is compared with.

It learns nothing, so an evaluation of it measures how often a goal is met
by chance at the final step of an episode (the floor of the success plots).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from poel_trainer.run.config import base_config

from poel_core.agent import EnvSpec, EpisodePlan


class RandomAgent:
    """Agent protocol with no model: ``update`` only counts."""

    progress_keys = ()

    def __init__(self, spec: EnvSpec, config: Mapping[str, Any] | None = None, device: str = "cpu",
                 seed: int = 0) -> None:
        self.spec = spec
        self.rng = np.random.default_rng(seed + 7919)
        self.updates = 0

    def plan_episode(self, episode: int, replay: Any, rng: np.random.Generator) -> EpisodePlan:
        return EpisodePlan("explore")

    def act(self, obs: Mapping[str, np.ndarray], state: Any, mode: str,
            goal: Mapping[str, np.ndarray] | None = None) -> tuple[np.ndarray, Any]:
        return self.rng.uniform(-1.0, 1.0, self.spec.action_dim).astype(np.float32), None

    def update(self, replay: Any, context: Any) -> dict[str, float]:
        self.updates += 1
        return {}

    def state_dict(self) -> dict[str, Any]:
        return {"rng": self.rng.bit_generator.state, "updates": self.updates}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.rng.bit_generator.state = dict(state["rng"])
        self.updates = int(state["updates"])


def _factory(spec: EnvSpec, config: Mapping[str, Any] | None = None, device: str = "cpu",
             seed: int = 0) -> RandomAgent:
    return RandomAgent(spec, config, device, seed)


#: The shared schedule's presets: the baseline has no config of its own (and no explorer: no ``method``).
PRESETS = {name: base_config(name) for name in ("smoke", "cpu", "paper")}
