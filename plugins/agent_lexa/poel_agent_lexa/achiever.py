"""The achiever's goal reward: LEXA's temporal distance (default) or feature cosine.

Temporal distance: D(e_i, e_j) regresses (j - i) / H for pairs i <= j of one
imagined rollout (embeddings from the embed head), plus a fraction of
negative pairs from different rollouts labelled 1; the reward is
-D(embed_hat_t, goal_embedding). Cosine: cos(embed_hat_t, goal_embedding);
max_cosine: the same with both vectors divided by the larger norm (Director)
(LEXA's cosine compares features; a goal given as one observation has no
history for the GRU state, so here both variants compare embeddings).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch
from torch import nn
from torch.nn import functional as F

from .nets import mlp
from .world_model import OBJECT_WIDTH, POSITION_WIDTH, PROPRIO


class Distance(nn.Module):
    """D: concat(e_i, e_j) (..., 2E) -> predicted normalised time gap (...)."""

    def __init__(self, embed_dim: int, cfg: Mapping[str, Any]) -> None:
        super().__init__()
        self.net = mlp(2 * embed_dim, 1, cfg["units"], cfg["layers"], act=nn.ReLU)
        self.opt = torch.optim.Adam(self.parameters(), lr=cfg["lr"], eps=1e-5)
        self.pairs, self.negatives, self.clip = cfg["pairs"], cfg["negatives"], cfg["clip"]

    def forward(self, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([a, b], -1)).squeeze(-1)

    def pairs_from(self, embeds: torch.Tensor, gen: torch.Generator | None = None) -> tuple[torch.Tensor, ...]:
        """Random training pairs from rollouts (H + 1, N, E): (e_i, e_j, target)."""
        steps, n = embeds.shape[:2]
        horizon = steps - 1
        dev = embeds.device
        k = self.pairs
        roll = torch.randint(0, n, (k,), device=dev, generator=gen)
        i = torch.randint(0, steps, (k,), device=dev, generator=gen)
        j = torch.randint(0, steps, (k,), device=dev, generator=gen)
        i, j = torch.minimum(i, j), torch.maximum(i, j)
        target = (j - i).float() / horizon
        ei, ej = embeds[i, roll], embeds[j, roll]
        neg = int(round(self.negatives * k))
        if neg and n > 1:  # j from another rollout: "far away", labelled 1
            other = (roll[:neg] + torch.randint(1, n, (neg,), device=dev, generator=gen)) % n
            ej = torch.cat([ej[neg:], embeds[j[:neg], other]])
            ei = torch.cat([ei[neg:], ei[:neg]])
            target = torch.cat([target[neg:], torch.ones(neg, device=dev)])
        return ei, ej, target

    def train_step(self, embeds: torch.Tensor) -> dict[str, float]:
        ei, ej, target = self.pairs_from(embeds.detach())
        loss = 0.5 * (self(ei, ej) - target).pow(2).mean()
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        nn.utils.clip_grad_norm_(self.parameters(), self.clip)
        self.opt.step()
        return {"distance/loss": loss.item()}


def cosine_reward(embed: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """cos(embed_t, goal): (H, N, E) x (N, E) -> (H, N)."""
    return F.cosine_similarity(embed, goal.expand_as(embed), dim=-1)


def max_cosine_reward(embed: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """(embed_t / m) . (goal / m) with m = max(|embed_t|, |goal|): (H, N, E) x (N, E) -> (H, N).

    Director's goal reward. Plain cosine is blind along the goal's own
    direction: an embedding that is the goal scaled by 1.3 scores 1. Dividing
    both by the larger norm keeps cosine's scale-free range (at most 1, equal
    to 1 only at the goal) while a norm mismatch lowers the reward.
    """
    goal = goal.expand_as(embed)
    m = torch.maximum(embed.norm(dim=-1), goal.norm(dim=-1)).clamp_min(1e-8)
    return (embed * goal).sum(-1) / m.pow(2)


def observation_reward(decoded: torch.Tensor, goal_obs: torch.Tensor,
                       weight: torch.Tensor | None = None) -> torch.Tensor:
    """-|w * (decoded_t - goal)| / sqrt(D), in the decoder's units: (H, N, D) x (N, D) [x (D,)] -> (H, N).

    For ``state`` observations, whose decoded space is fixed and meaningful:
    the reward keeps its scale while the world model trains, and does not
    saturate near the goal as cosine does. ``weight`` (D,), if given, scales
    each number of the state vector (:func:`goal_weights`); None weighs all alike.
    """
    diff = decoded - goal_obs
    if weight is not None:
        diff = diff * weight
    return -diff.norm(dim=-1) / goal_obs.shape[-1] ** 0.5


def goal_weights(obs_dim: int, object_weight: float) -> torch.Tensor | None:
    """The observation reward's per-number weights (D,): ``object_weight`` on each cube's position.

    Why: in the decoder's units a pushing goal's cube is 8% of the squared
    start-to-goal distance (``poel probe``'s ``goal_reward_parts``), so an
    achiever that matches the arm's pose and leaves the cube where it was
    already earns most of the reward, while the pushing test looks at the cube
    alone. Only the positions are weighted: no success test reads a cube's
    orientation. None for a weight of 1 (the reward as it was).
    """
    if object_weight == 1.0:
        return None
    w = torch.ones(obs_dim)
    for base in range(PROPRIO, obs_dim, OBJECT_WIDTH):
        w[base:base + POSITION_WIDTH] = object_weight
    return w


#: Goal rewards computed from embeddings alone (``agent.achiever.reward``), besides ``temporal``.
GOAL_REWARDS = {"cosine": cosine_reward, "max_cosine": max_cosine_reward}
