"""ALAN*'s environment-change reward: how far the objects moved since the episode started.

A head on the features regresses each object's displacement from its
position at the episode start (the robot is not an object, so moving the arm
alone earns nothing); in imagination the reward is the predicted total
displacement, differentiable with respect to the features. Training needs
the episode-start positions in the replay (``initial_positions`` (B, T, N, 3)),
which :class:`poel_trainer.methods.InitialPositions` records.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from poel_task_tabletop import labels

from poel_core.reward import RewardContext

from .heads import ObjectHead


class EnvChange(ObjectHead):
    """``env_change``: reward (...,) = sum over objects of predicted displacement (m), clipped at ``cap``."""

    name = "env_change"

    def __init__(self, cap: float = 0.5, **options: Any) -> None:
        super().__init__(**options)
        self.cap = cap
        self.needs = frozenset({"features", "object_positions", "initial_positions"})

    def targets(self, batch: Mapping[str, Any]) -> np.ndarray:
        """Displacement (B, T, N) in metres since the episode start."""
        if "initial_positions" not in batch:
            raise KeyError("env_change needs 'initial_positions' in the replay; run it through poel_trainer.methods "
                           "(poel run --method alan), which records them")
        return labels.displacement(batch["object_positions"], batch["initial_positions"])

    def __call__(self, batch: Mapping[str, Any], context: RewardContext | None = None) -> Any:
        as_numpy = isinstance(batch["features"], np.ndarray)
        pred = self.forward(self.features(batch)).clamp(min=0.0)  # (..., N)
        reward = pred.sum(-1).clamp(max=self.cap)
        return reward.detach().cpu().numpy() if as_numpy else reward

    def train_step(self, batch: Mapping[str, Any], context: RewardContext | None = None) -> dict[str, float]:
        y = torch.as_tensor(self.targets(batch), dtype=torch.float32, device=self.device)  # (B, T, N)
        pred = self.forward(self.features(batch).detach())
        loss = (pred - y).pow(2).mean()
        norm = self.optimise(loss)
        return {"env_change/loss": loss.item(), "env_change/grad_norm": norm,
                "env_change/mean_displacement": y.mean().item()}
