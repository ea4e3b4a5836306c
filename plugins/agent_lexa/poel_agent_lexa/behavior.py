"""Actor-critic in imagination, shared by the explorer and the (goal-conditioned) achiever.

From every posterior state of the batch (N = B x T starts) the actor rolls
the RSSM prior forward for ``horizon`` steps; rewards of the imagined states
give lambda-returns bootstrapped with a slow value copy. The actor maximises
the returns by backpropagating through the dynamics (world-model weights
frozen, not detached), the value regresses them.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from typing import Any

import torch
from torch import nn

from .nets import Actor, mlp
from .rssm import RSSM, State

#: False: let gradients also fill the frozen modules' weight .grad (the naive reference; same result, more work).
FREEZE = True


@contextmanager
def frozen(*modules: nn.Module) -> Iterator[None]:
    """Gradients flow through these modules but not into their weights."""
    if not FREEZE:
        yield
        return
    params = [p for m in modules for p in m.parameters() if p.requires_grad]
    for p in params:
        p.requires_grad_(False)
    try:
        yield
    finally:
        for p in params:
            p.requires_grad_(True)


def lambda_return(reward: torch.Tensor, value: torch.Tensor, gamma: float, lam: float) -> torch.Tensor:
    """TD(lambda) targets R_t, t < H, from rewards (H, N) of states 1..H and values (H + 1, N) of states 0..H."""
    last = value[-1]
    out = []
    for t in reversed(range(reward.shape[0])):
        last = reward[t] + gamma * ((1 - lam) * value[t + 1] + lam * last)
        out.append(last)
    return torch.stack(out[::-1])  # (H, N)


class ActorCritic(nn.Module):
    """Actor, value and slow value over features (and an optional goal vector)."""

    def __init__(self, feat_dim: int, goal_dim: int, action_dim: int, cfg: Mapping[str, Any]) -> None:
        super().__init__()
        inp = feat_dim + goal_dim
        # norm: LayerNorm in the hidden layers keeps unbounded inputs (stochastic means, embeddings) from
        # saturating the tanh mean, where the actor's gradient vanishes
        self.actor = Actor(inp, action_dim, cfg["actor_units"], cfg["actor_layers"], cfg["norm"])
        self.value = mlp(inp, 1, cfg["value_units"], cfg["value_layers"], norm=cfg["norm"])
        self.slow_value = copy.deepcopy(self.value).requires_grad_(False)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg["actor_lr"], eps=1e-5)
        self.value_opt = torch.optim.Adam(self.value.parameters(), lr=cfg["value_lr"], eps=1e-5)
        self.horizon, self.gamma, self.lam = cfg["horizon"], cfg["gamma"], cfg["lambda"]
        self.entropy, self.slow_every, self.clip = cfg["entropy"], cfg["slow_every"], cfg["clip"]
        self.updates = 0

    def _inp(self, feat: torch.Tensor, goal: torch.Tensor | None) -> torch.Tensor:
        if goal is None:
            return feat
        return torch.cat([feat, goal.expand(*feat.shape[:-1], goal.shape[-1])], -1)

    def policy(self, feat: torch.Tensor, goal: torch.Tensor | None, sample: bool) -> torch.Tensor:
        mean, std = self.actor(self._inp(feat, goal))
        return Actor.sample(mean, std) if sample else mean

    def imagine(self, rssm: RSSM, start: State, goal: torch.Tensor | None) -> dict[str, torch.Tensor]:
        """Roll the prior forward: feat (H + 1, N, F), action (H, N, A), entropy (H, N)."""
        state = start
        feats, actions, ents = [RSSM.feat(start)], [], []
        for _ in range(self.horizon):
            mean, std = self.actor(self._inp(feats[-1].detach(), goal))
            action = Actor.sample(mean, std)
            state = rssm.img_step(state, action)
            feats.append(RSSM.feat(state))
            actions.append(action)
            ents.append(Actor.entropy(std))
        return {"feat": torch.stack(feats), "action": torch.stack(actions), "entropy": torch.stack(ents)}

    def train_step(self, rssm: RSSM, start: State, reward_fn: Callable[[dict[str, torch.Tensor]], torch.Tensor],
                   goal: torch.Tensor | None = None, frozen_modules: tuple[nn.Module, ...] = ()) -> tuple[
                       dict[str, float], dict[str, torch.Tensor]]:
        """One actor and one value step; returns metrics and the (detached) imagined rollout."""
        with frozen(rssm, self.value, self.slow_value, *frozen_modules):
            traj = self.imagine(rssm, start, goal)
            reward = reward_fn(traj)  # (H, N)
            target_v = self.slow_value(self._inp(traj["feat"], goal)).squeeze(-1)  # (H + 1, N)
            ret = lambda_return(reward, target_v, self.gamma, self.lam)  # (H, N)
            weight = torch.cumprod(torch.full_like(ret[:, :1], self.gamma), 0).detach() / self.gamma  # (H, 1)
            actor_loss = -(weight * ret).mean() - self.entropy * (weight * traj["entropy"]).mean()
        self.actor_opt.zero_grad(set_to_none=True)
        actor_loss.backward()
        actor_norm = nn.utils.clip_grad_norm_(self.actor.parameters(), self.clip)
        self.actor_opt.step()
        feat = traj["feat"][:-1].detach()
        value = self.value(self._inp(feat, goal)).squeeze(-1)
        value_loss = 0.5 * (weight * (value - ret.detach()).pow(2)).mean()
        self.value_opt.zero_grad(set_to_none=True)
        value_loss.backward()
        value_norm = nn.utils.clip_grad_norm_(self.value.parameters(), self.clip)
        self.value_opt.step()
        self.updates += 1
        if self.updates % self.slow_every == 0:
            self.slow_value.load_state_dict(self.value.state_dict())
        metrics = {"actor": actor_loss.item(), "value": value_loss.item(), "reward": reward.mean().item(),
                   "return": ret.mean().item(), "entropy": traj["entropy"].mean().item(),
                   "actor_grad": actor_norm.item(), "value_grad": value_norm.item()}
        return metrics, {k: v.detach() for k, v in traj.items()}
