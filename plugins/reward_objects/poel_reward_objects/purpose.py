"""POEL's Proximity and Lifting Purpose Models as binary heads on the world model's features.

One head predicts the label for every scene object at once (one logit per
object) and is trained on all of them, every update, with the core's label
functions applied to the replay's object positions. The purpose only picks
columns: in imagination the reward is 1 when the head says the condition
holds for at least one relevant object. So the same heads serve any purpose,
a purpose given later (or changed on resume) needs no retraining, and the
irrelevant objects' labels are still training signal for the shared layers.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from poel_task_tabletop import labels
from torch.nn import functional as F

from poel_core.reward import RewardContext

from .heads import ObjectHead

KINDS = {"purpose_proximity": "proximity", "purpose_lifting": "lifting"}


class PurposeHead(ObjectHead):
    """``purpose_proximity`` or ``purpose_lifting``: reward (...,) in {0, 1}."""

    def __init__(self, name: str, *, balance: float = 10.0, soft: bool = False, **options: Any) -> None:
        super().__init__(**options)
        if name not in KINDS:
            raise ValueError(f"unknown purpose head {name!r}; choose one of: {', '.join(KINDS)}")
        self.name = name
        self.kind = KINDS[name]
        self.balance = balance  # positives are rare: weight them up to this factor
        self.soft = soft  # reward the probability instead of the thresholded label
        self.needs = frozenset({"features", "ee_position", "object_positions", "initial_heights"})

    def targets(self, batch: Mapping[str, Any]) -> np.ndarray:
        """Labels (B, T, N) from the batch's ground-truth or detected positions."""
        objects = np.asarray(batch["object_positions"], dtype=np.float64)  # (B, T, N, 3)
        if self.kind == "proximity":
            return labels.proximity(np.asarray(batch["ee_position"], dtype=np.float64), objects)
        return labels.lifting(objects, np.asarray(batch["initial_heights"], dtype=np.float64))

    def __call__(self, batch: Mapping[str, Any], context: RewardContext | None = None) -> Any:
        as_numpy = isinstance(batch["features"], np.ndarray)
        ctx = context or RewardContext()
        cols = self.columns(ctx.object_names, ctx.relevant)
        logits = self.forward(self.features(batch))  # (..., N)
        if not cols:  # no purpose: this term gives nothing (LEXA behaviour)
            reward = torch.zeros(logits.shape[:-1], device=logits.device)
        else:
            p = torch.sigmoid(logits.index_select(-1, torch.tensor(cols, device=logits.device)))  # (..., R)
            reward = p.max(-1).values if self.soft else (p > 0.5).float().max(-1).values
        return reward.detach().cpu().numpy() if as_numpy else reward

    def loss(self, batch: Mapping[str, Any]) -> tuple[torch.Tensor, dict[str, float]]:
        y = torch.as_tensor(self.targets(batch), dtype=torch.float32, device=self.device)  # (B, T, N)
        logits = self.forward(self.features(batch).detach())  # (B, T, N)
        pos = y.mean().item()
        weight = min(self.balance, (1 - pos) / pos) if pos > 0 else 1.0
        loss = F.binary_cross_entropy_with_logits(logits, y, pos_weight=torch.tensor(weight, device=self.device))
        acc = ((logits > 0).float() == y).float().mean().item()
        return loss, {f"{self.name}/positive_rate": pos, f"{self.name}/accuracy": acc}

    def train_step(self, batch: Mapping[str, Any], context: RewardContext | None = None) -> dict[str, float]:
        loss, stats = self.loss(batch)
        norm = self.optimise(loss)
        return {f"{self.name}/loss": loss.item(), f"{self.name}/grad_norm": norm, **stats,
                **self.per_object(batch, context)}

    def per_object(self, batch: Mapping[str, Any], context: RewardContext | None) -> dict[str, float]:
        """Each object's label rate in the batch, ``<name>/positive_rate/<object>``: what a purpose change
        switches between (the heads learn every object's column; the purpose picks which are rewarded)."""
        names = list(context.object_names) if context is not None and context.object_names else []
        y = self.targets(batch)  # (B, T, N)
        if len(names) != y.shape[-1]:
            return {}
        rates = y.reshape(-1, y.shape[-1]).mean(0)
        return {f"{self.name}/positive_rate/{n}": float(r) for n, r in zip(names, rates, strict=True)}
