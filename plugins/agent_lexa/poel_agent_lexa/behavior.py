"""Actor-critic in imagination, shared by the explorer and the (goal-conditioned) achiever.

From every posterior state of the batch (N = B x T starts) the actor rolls
the RSSM prior forward for ``horizon`` steps; rewards of the imagined states
give lambda-returns bootstrapped with a slow value copy. The actor maximises
the returns by backpropagating through the dynamics (world-model weights
frozen, not detached), the value regresses them.

:func:`train_jointly` trains several actor-critics (the explorer and the
achiever) on one rollout of the stacked starts: the RSSM runs once on
(M N) rows instead of M times on N, and one backward pass serves every
actor (their parameters are disjoint and the rows independent, so each
gets exactly the gradient of its own loss). The noise of every sample is
drawn beforehand by :func:`draw_noise` in the same order for both paths,
so the joint and the one-at-a-time path compute the same numbers.
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import torch
from torch import nn

from poel_core.errors import ConfigError

from .nets import Actor, mlp
from .rssm import RSSM, State

#: False: let gradients also fill the frozen modules' weight .grad (the naive reference; same result, more work).
FREEZE = True
#: False: TD(lambda) returns by the step-by-step recursion (the reference) instead of one matrix product.
RETURNS_AS_PRODUCT = True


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
    """TD(lambda) targets R_t, t < H, from rewards (H, N) of states 1..H and values (H + 1, N) of states 0..H.

    The recursion R_t = b_t + gamma lam R_{t+1}, b_t = r_t + gamma (1 - lam) v_{t+1}, R_H = v_H,
    is linear, so the fast path (``RETURNS_AS_PRODUCT``) solves it as one (H, H + 1) matrix product:
    R = L [b; v_H] with L[t, k] = (gamma lam)^(k - t) for k >= t (k = H weighs v_H). The loop of the reference
    path is 2 H small ops forward and more backward; the product is a handful, the same
    numbers up to fp32 summation order.
    """
    if RETURNS_AS_PRODUCT:
        b = torch.cat([reward + gamma * (1 - lam) * value[1:], value[-1:]]).float()  # (H + 1, N)
        with torch.autocast(b.device.type, enabled=False):  # fp32 weights: (gamma lam)^k would round in bf16
            return _lambda_matrix(reward.shape[0], gamma, lam, b.device) @ b  # (H, H + 1) @ (H + 1, N)
    last = value[-1]
    out = []
    for t in reversed(range(reward.shape[0])):
        last = reward[t] + gamma * ((1 - lam) * value[t + 1] + lam * last)
        out.append(last)
    return torch.stack(out[::-1])  # (H, N)


@functools.lru_cache(maxsize=16)
def _lambda_matrix(horizon: int, gamma: float, lam: float, device: torch.device) -> torch.Tensor:
    """L (H, H + 1): L[t, k] = (gamma lam)^(k - t) for k >= t, else 0 (column H weighs v_H). Never written to."""
    t = torch.arange(horizon, dtype=torch.float64)[:, None]
    k = torch.arange(horizon + 1, dtype=torch.float64)[None]
    out = torch.where(k >= t, (gamma * lam) ** (k - t).clamp(min=0), torch.zeros((), dtype=torch.float64))
    return out.to(dtype=torch.float32, device=device)


#: ``return_norm`` choices: none (the actor maximises the returns as they are) | percentile (see ReturnScale).
RETURN_NORMS = ("none", "percentile")


class ReturnScale:
    """The actor's returns divided by a running estimate of their spread (``return_norm: percentile``).

    Why: with Adam, dividing the actor's whole loss by a constant changes
    nothing; what the scale changes is the weight of the entropy bonus
    against the returns. Returns of the state-mode achiever grow to a few
    hundred (a reward of about -4 per step discounted at 0.99), so the
    entropy bonus of 1e-4 stops counting, the policy's entropy falls through
    0 and every method's success drops at 40-60k env steps (docs/results.md).
    As in DreamerV3, the returns are divided by max(limit, S), S an
    exponential moving average of the 95th minus the 5th percentile of the
    imagined returns, so returns that spread over less than ``limit`` are
    not amplified (sparse rewards keep their exploration).
    """

    def __init__(self, mode: str, decay: float, limit: float, section: str) -> None:
        if mode not in RETURN_NORMS:
            raise ConfigError(f"agent.{section}.return_norm {mode!r} is not valid",
                              f"choose one of: {', '.join(RETURN_NORMS)}")
        if not 0.0 <= decay < 1.0:
            raise ConfigError(f"agent.{section}.return_norm_decay must be in [0, 1), got {decay!r}",
                              f"set agent.{section}.return_norm_decay=0.99, say")
        if not limit > 0.0:
            raise ConfigError(f"agent.{section}.return_norm_limit must be positive, got {limit!r}",
                              f"set agent.{section}.return_norm_limit=1.0, say")
        self.mode, self.decay, self.limit = mode, float(decay), float(limit)
        self.spread: float | None = None  # the running 95th - 5th percentile; None before the first update

    def divisor(self, ret: torch.Tensor) -> float:
        """The number to divide this update's returns (H, N) by; moves the running spread (call once per update)."""
        if self.mode == "none":
            return 1.0
        flat = ret.detach().float().flatten()
        q = torch.quantile(flat, flat.new_tensor([0.05, 0.95])).tolist()  # one copy out
        new = q[1] - q[0]
        self.spread = new if self.spread is None else self.decay * self.spread + (1.0 - self.decay) * new
        return max(self.limit, self.spread)

    def metrics(self) -> dict[str, float]:
        """``return_scale``: the divisor of the last update (only with a norm)."""
        if self.mode == "none" or self.spread is None:
            return {}
        return {"return_scale": max(self.limit, self.spread)}


class ActorCritic(nn.Module):
    """Actor, value and slow value over features (and an optional goal vector)."""

    def __init__(self, feat_dim: int, goal_dim: int, action_dim: int, cfg: Mapping[str, Any],
                 section: str = "explorer") -> None:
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
        self.return_scale = ReturnScale(str(cfg.get("return_norm", "none")), float(cfg.get("return_norm_decay", 0.99)),
                                        float(cfg.get("return_norm_limit", 1.0)), section)
        self.updates = 0

    def _inp(self, feat: torch.Tensor, goal: torch.Tensor | None) -> torch.Tensor:
        if goal is None:
            return feat
        return torch.cat([feat, goal.expand(*feat.shape[:-1], goal.shape[-1])], -1)

    def policy(self, feat: torch.Tensor, goal: torch.Tensor | None, sample: bool) -> torch.Tensor:
        mean, std = self.actor(self._inp(feat, goal))
        return Actor.sample(mean, std) if sample else mean

    def imagine(self, rssm: RSSM, start: State, goal: torch.Tensor | None,
                noise: Mapping[str, torch.Tensor] | None = None) -> dict[str, torch.Tensor]:
        """Roll the prior forward: feat (H + 1, N, F), action (H, N, A), entropy (H, N).

        ``noise``: pre-drawn standard normals, ``action`` (H, N, A) and ``stoch`` (H, N, S).
        """
        state = start
        feats, actions, ents = [RSSM.feat(start)], [], []
        for t in range(self.horizon):
            mean, std = self.actor(self._inp(feats[-1].detach(), goal))
            action = Actor.sample(mean, std, None if noise is None else noise["action"][t])
            state = rssm.img_step(state, action, noise=None if noise is None else noise["stoch"][t])
            feats.append(RSSM.feat(state))
            actions.append(action)
            ents.append(Actor.entropy(std))
        return {"feat": torch.stack(feats), "action": torch.stack(actions), "entropy": torch.stack(ents)}

    def actor_loss(self, traj: Mapping[str, torch.Tensor], reward: torch.Tensor,
                   goal: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(actor loss, lambda-returns (H, N), discount weights (H, 1)) of one imagined rollout."""
        target_v = self.slow_value(self._inp(traj["feat"], goal)).squeeze(-1)  # (H + 1, N)
        ret = lambda_return(reward, target_v, self.gamma, self.lam)  # (H, N)
        weight = torch.cumprod(torch.full_like(ret[:, :1], self.gamma), 0).detach() / self.gamma  # (H, 1)
        scale = self.return_scale.divisor(ret)
        loss = -(weight * ret).mean() / scale - self.entropy * (weight * traj["entropy"]).mean()
        return loss, ret, weight

    def value_loss(self, traj: Mapping[str, torch.Tensor], ret: torch.Tensor, weight: torch.Tensor,
                   goal: torch.Tensor | None) -> torch.Tensor:
        feat = traj["feat"][:-1].detach()
        value = self.value(self._inp(feat, goal)).squeeze(-1)  # (H, N)
        return 0.5 * (weight * (value - ret.detach()).pow(2)).mean()

    def after_step(self) -> None:
        """Count the update; copy the value into the slow value every ``slow_every`` updates."""
        self.updates += 1
        if self.updates % self.slow_every == 0:
            self.slow_value.load_state_dict(self.value.state_dict())

    def train_step(self, rssm: RSSM, start: State, reward_fn: Callable[[dict[str, torch.Tensor]], torch.Tensor],
                   goal: torch.Tensor | None = None, frozen_modules: tuple[nn.Module, ...] = (),
                   noise: Mapping[str, torch.Tensor] | None = None) -> tuple[
                       dict[str, float], dict[str, torch.Tensor]]:
        """One actor and one value step; returns metrics and the (detached) imagined rollout."""
        with frozen(rssm, self.value, self.slow_value, *frozen_modules):
            traj = self.imagine(rssm, start, goal, noise)
            reward = reward_fn(traj)  # (H, N)
            actor_loss, ret, weight = self.actor_loss(traj, reward, goal)
        self.actor_opt.zero_grad(set_to_none=True)
        actor_loss.backward()
        actor_norm = nn.utils.clip_grad_norm_(self.actor.parameters(), self.clip)
        self.actor_opt.step()
        value_loss = self.value_loss(traj, ret, weight, goal)
        self.value_opt.zero_grad(set_to_none=True)
        value_loss.backward()
        value_norm = nn.utils.clip_grad_norm_(self.value.parameters(), self.clip)
        self.value_opt.step()
        self.after_step()
        metrics = _metrics(actor_loss, value_loss, reward, ret, traj, actor_norm, value_norm)
        return metrics | self.return_scale.metrics(), _detach(traj)


def _metrics(actor_loss: torch.Tensor, value_loss: torch.Tensor, reward: torch.Tensor, ret: torch.Tensor,
             traj: Mapping[str, torch.Tensor], actor_norm: torch.Tensor, value_norm: torch.Tensor) -> dict[str, float]:
    values = torch.stack([actor_loss.detach(), value_loss.detach(), reward.detach().mean(), ret.detach().mean(),
                          traj["entropy"].detach().mean(), actor_norm, value_norm]).tolist()  # one copy out
    return dict(zip(("actor", "value", "reward", "return", "entropy", "actor_grad", "value_grad"), values,
                    strict=True))


def _detach(traj: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    return {k: v.detach() for k, v in traj.items()}


def draw_noise(horizon: int, n: int, action_dim: int, stoch_dim: int, device: torch.device) -> dict[str, torch.Tensor]:
    """The standard normals one imagined rollout consumes: action (H, N, A) and stoch (H, N, S)."""
    return {"action": torch.randn(horizon, n, action_dim, device=device),
            "stoch": torch.randn(horizon, n, stoch_dim, device=device)}


@dataclass
class Learner:
    """One actor-critic's share of a joint step: its goal, reward function, frozen modules and noise."""

    ac: ActorCritic
    reward_fn: Callable[[dict[str, torch.Tensor]], torch.Tensor]
    goal: torch.Tensor | None = None
    frozen_modules: tuple[nn.Module, ...] = ()
    noise: Mapping[str, torch.Tensor] | None = None


def imagine_jointly(rssm: RSSM, start: State, learners: Sequence[Learner]) -> list[dict[str, torch.Tensor]]:
    """One rollout of the starts stacked M times, each block driven by its own actor.

    Returns one trajectory per learner, each as :meth:`ActorCritic.imagine` returns it.
    """
    n = start["deter"].shape[0]
    m = len(learners)
    horizon = learners[0].ac.horizon
    state = {k: v.repeat(m, 1) for k, v in start.items()}  # (M N, ...)
    noise = {k: torch.cat([ln.noise[k] for ln in learners], 1) for k in ("action", "stoch")}  # (H, M N, .)
    feats, actions, stds = [RSSM.feat(state)], [], []
    for t in range(horizon):
        feat = feats[-1].detach()
        outs = [ln.ac.actor(ln.ac._inp(feat[i * n:(i + 1) * n], ln.goal)) for i, ln in enumerate(learners)]
        mean = torch.cat([o[0] for o in outs])  # (M N, A)
        std = torch.cat([o[1] for o in outs])
        action = Actor.sample(mean, std, noise["action"][t])
        state = rssm.img_step(state, action, noise=noise["stoch"][t])
        feats.append(RSSM.feat(state))
        actions.append(action)
        stds.append(std)
    whole = {"feat": torch.stack(feats), "action": torch.stack(actions),
             "entropy": Actor.entropy(torch.stack(stds))}  # one entropy for all steps: (H, M N)
    return [{k: v[:, i * n:(i + 1) * n] for k, v in whole.items()} for i in range(m)]


def train_jointly(rssm: RSSM, start: State, learners: Sequence[Learner]) -> list[
        tuple[dict[str, float], dict[str, torch.Tensor]]]:
    """One actor and one value step for every learner, as ``train_step`` one after another would do.

    Every learner needs pre-drawn ``noise`` and the same horizon.
    """
    acs = [ln.ac for ln in learners]
    if len({ac.horizon for ac in acs}) != 1 or any(ln.noise is None for ln in learners):
        raise ValueError("joint imagination needs one horizon and pre-drawn noise for every learner")
    frozen_all = [m for ac in acs for m in (ac.value, ac.slow_value)]
    frozen_all += [m for ln in learners for m in ln.frozen_modules]
    with frozen(rssm, *frozen_all):
        trajs = imagine_jointly(rssm, start, learners)
        rewards = [ln.reward_fn(traj) for ln, traj in zip(learners, trajs, strict=True)]  # (H, N) each
        parts = [ln.ac.actor_loss(traj, r, ln.goal) for ln, traj, r in zip(learners, trajs, rewards, strict=True)]
    for ac in acs:
        ac.actor_opt.zero_grad(set_to_none=True)
    torch.stack([p[0] for p in parts]).sum().backward()
    actor_norms = [nn.utils.clip_grad_norm_(ac.actor.parameters(), ac.clip, foreach=True) for ac in acs]
    for ac in acs:
        ac.actor_opt.step()
    value_losses = [ln.ac.value_loss(traj, p[1], p[2], ln.goal) for ln, traj, p in zip(learners, trajs, parts,
                                                                                        strict=True)]
    for ac in acs:
        ac.value_opt.zero_grad(set_to_none=True)
    torch.stack(value_losses).sum().backward()
    value_norms = [nn.utils.clip_grad_norm_(ac.value.parameters(), ac.clip, foreach=True) for ac in acs]
    out = []
    for i, ac in enumerate(acs):
        ac.value_opt.step()
        ac.after_step()
        metrics = _metrics(parts[i][0], value_losses[i], rewards[i], parts[i][1], trajs[i], actor_norms[i],
                           value_norms[i])
        out.append((metrics | ac.return_scale.metrics(), _detach(trajs[i])))
    return out
