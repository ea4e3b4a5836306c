"""Plan2Explore disagreement: K heads predict the next stochastic state; reward = log of their spread.

The K heads are one module with stacked weights (K, in, out), so the whole
ensemble is a chain of ``torch.baddbmm`` calls instead of K separate MLPs:
the same arithmetic, one kernel per layer.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from torch import nn

from poel_core.reward import RewardContext


class Ensemble(nn.Module):
    """K independent MLPs (ELU) evaluated together: (N, in) -> (K, N, out)."""

    def __init__(self, k: int, inp: int, out: int, units: int = 400, layers: int = 4) -> None:
        super().__init__()
        sizes = [inp] + [units] * layers + [out]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for a, b in zip(sizes[:-1], sizes[1:], strict=True):
            w = torch.empty(k, a, b)
            for i in range(k):  # each head initialised like its own nn.Linear
                nn.init.kaiming_uniform_(w[i].T, a=math.sqrt(5))
            self.weights.append(nn.Parameter(w))
            self.biases.append(nn.Parameter(torch.empty(k, 1, b).uniform_(-1 / math.sqrt(a), 1 / math.sqrt(a))))
        self.k = k
        self.act = nn.ELU()  # a module, so a host agent may swap in a faster ELU of the same function
        self.naive = False  # True: one head at a time (the reference the fused path is benchmarked against)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.naive:
            return self._forward_per_head(x)
        h = x.unsqueeze(0).expand(self.k, *x.shape)  # (K, N, in)
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            h = torch.baddbmm(b, h, w)  # (K, N, units)
            if i < last:
                h = self.act(h)
        return h  # (K, N, out)

    def _forward_per_head(self, x: torch.Tensor) -> torch.Tensor:
        outs = []
        last = len(self.weights) - 1
        for k in range(self.k):
            h = x
            for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
                h = torch.addmm(b[k], h, w[k])
                if i < last:
                    h = self.act(h)
            outs.append(h)
        return torch.stack(outs)


def _std(mu: torch.Tensor, naive: bool = False) -> torch.Tensor:
    """Unbiased std over the heads: (K, N, S) -> (N, S).

    Written out because ``Tensor.std(0)`` over the leading dim takes a slow
    strided path on CPU: 4 ms against 0.2 ms for (5, 1920, 16).
    """
    if naive:
        return mu.std(0)
    dev = mu - mu.mean(0)
    return (dev.pow(2).sum(0) / (mu.shape[0] - 1)).sqrt()


class Disagreement(nn.Module):
    """The reward term: ``features`` (..., F) [+ ``action``] -> log mean std across heads (...)."""

    name = "disagreement"
    needs = frozenset({"features"})
    learned = True

    def __init__(self, feature_dim: int, stoch_dim: int, action_dim: int = 0, device: str = "cpu",
                 heads: int = 10, units: int = 400, layers: int = 4, lr: float = 3e-4, eps: float = 1e-5,
                 clip: float = 100.0, action_cond: bool = False, **_: Any) -> None:
        super().__init__()
        self.action_cond = action_cond
        inp = feature_dim + (action_dim if action_cond else 0)
        self.net = Ensemble(heads, inp, stoch_dim, units, layers)
        self.clip = clip
        self.to(device)
        self.opt = torch.optim.Adam(self.parameters(), lr=lr, eps=eps)
        self.device = device

    def _inputs(self, batch: Mapping[str, Any]) -> torch.Tensor:
        x = torch.as_tensor(batch["features"], dtype=torch.float32, device=self.device)
        if self.action_cond:
            x = torch.cat([x, torch.as_tensor(batch["action"], dtype=torch.float32, device=self.device)], -1)
        return x

    def __call__(self, batch: Mapping[str, Any], context: RewardContext | None = None) -> Any:
        as_numpy = isinstance(batch["features"], np.ndarray)
        x = self._inputs(batch)
        lead = x.shape[:-1]
        mu = self.net(x.reshape(-1, x.shape[-1]))  # (K, N, S)
        reward = torch.log(_std(mu, self.net.naive).mean(-1) + 1e-8).reshape(lead)  # (...)
        return reward.detach().cpu().numpy() if as_numpy else reward

    def loss(self, batch: Mapping[str, Any]) -> torch.Tensor:
        """-sum_k mean log N(stoch_{t+1}; mu_k(feat_t), 1) over a (B, T) batch (constants dropped)."""
        feat = torch.as_tensor(batch["features"], dtype=torch.float32, device=self.device)
        stoch = torch.as_tensor(batch["stoch"], dtype=torch.float32, device=self.device)
        x = feat[:, :-1]
        if self.action_cond:  # action[:, t + 1] is the action taken after observation t
            x = torch.cat([x, torch.as_tensor(batch["action"], device=self.device)[:, 1:]], -1)
        target = stoch[:, 1:].reshape(-1, stoch.shape[-1])  # (N, S)
        mu = self.net(x.reshape(-1, x.shape[-1]).detach())  # (K, N, S)
        valid = torch.ones(target.shape[0], device=self.device)
        if "is_first" in batch:  # a window never crosses an episode, but stay safe
            valid = 1.0 - torch.as_tensor(batch["is_first"], device=self.device)[:, 1:].reshape(-1).float()
        nll = 0.5 * (mu - target.detach()).pow(2).sum(-1)  # (K, N)
        return ((nll * valid).sum(-1) / valid.sum().clamp(min=1)).sum()

    def train_step(self, batch: Mapping[str, Any], context: RewardContext | None = None) -> dict[str, float]:
        loss = self.loss(batch)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        norm = nn.utils.clip_grad_norm_(self.parameters(), self.clip)
        self.opt.step()
        loss_v, norm_v = torch.stack([loss.detach(), norm]).tolist()
        return {"disagreement/loss": loss_v, "disagreement/grad_norm": norm_v}

    def checkpoint(self) -> dict[str, Any]:
        from poel_core.statetree import to_numpy

        return {"model": to_numpy(self.state_dict()), "opt": to_numpy(self.opt.state_dict())}

    def restore(self, state: Mapping[str, Any]) -> None:
        from poel_core.statetree import to_torch

        self.load_state_dict(to_torch(state["model"], self.device))
        self.opt.load_state_dict(to_torch(state["opt"], "cpu"))
