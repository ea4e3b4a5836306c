"""A small MLP head on world-model features with one output per scene object, and its checkpointing."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch
from torch import nn

from poel_core.statetree import to_numpy, to_torch


def mlp(inp: int, out: int, units: int, layers: int) -> nn.Sequential:
    mods: list[nn.Module] = []
    size = inp
    for _ in range(layers):
        mods += [nn.Linear(size, units), nn.ELU()]
        size = units
    mods.append(nn.Linear(size, out))
    return nn.Sequential(*mods)


class ObjectHead(nn.Module):
    """features (..., F) -> (..., N): one output per scene object, trained by the subclass's loss."""

    name = "object_head"
    needs: frozenset[str] = frozenset({"features"})
    learned = True

    def __init__(self, feature_dim: int, stoch_dim: int = 0, action_dim: int = 0, device: str = "cpu",
                 objects: int = 3, units: int = 128, layers: int = 2, lr: float = 3e-4, eps: float = 1e-5,
                 clip: float = 100.0, **_: Any) -> None:
        super().__init__()
        self.net = mlp(feature_dim, objects, units, layers)
        self.objects = objects
        self.clip = clip
        self.device = device
        self.to(device)
        self.opt = torch.optim.Adam(self.parameters(), lr=lr, eps=eps)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.net(features)

    def features(self, batch: Mapping[str, Any]) -> torch.Tensor:
        return torch.as_tensor(batch["features"], dtype=torch.float32, device=self.device)

    def columns(self, names: Any, wanted: Any) -> list[int]:
        """Indices of ``wanted`` object names in the batch's object order ``names``."""
        names = list(names)
        return [names.index(n) for n in wanted if n in names]

    def optimise(self, loss: torch.Tensor) -> float:
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        norm = nn.utils.clip_grad_norm_(self.parameters(), self.clip)
        self.opt.step()
        return float(norm)

    def checkpoint(self) -> dict[str, Any]:
        return {"model": to_numpy(self.state_dict()), "opt": to_numpy(self.opt.state_dict())}

    def restore(self, state: Mapping[str, Any]) -> None:
        self.load_state_dict(to_torch(state["model"], self.device))
        self.opt.load_state_dict(to_torch(state["opt"], "cpu"))

