"""Where a state-mode world model's reconstruction loss goes: the arm, the cubes' places, their turns.

The decoder's loss is one sum over the 29 numbers of the state vector, so a
group that is hard to predict can take the model's capacity from one that
matters more. Measured on the g95 grid's ALAN* run at scale 10: the cubes'
quaternions were three quarters of the loss while the arm, whose place every
goal depends on, was 8% of it, and the posterior knew the hand to 8 cm.
These numbers show that split for any model: the loss in nats and the median
error in the observation's units (m, rad) of each group.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch

from .rssm import RSSM
from .world_model import OBJECT_WIDTH, POSITION_WIDTH, PROPRIO


def recon_parts(wm: Any, batch: Mapping[str, torch.Tensor]) -> dict[str, float]:
    """``{group}_nats`` (mean per step) and ``{group}_error`` (median, m or rad) over a (B, T) batch.

    Groups: ``arm`` (the proprioception: joints, gripper, end effector), ``cube_position`` and
    ``cube_orientation`` (quaternion numbers), each over all cubes. The posterior's sample is
    decoded, as in the loss.
    """
    with torch.no_grad():
        _, post, _, _ = wm.loss(batch)
        target = wm.target(batch)  # (B, T, D), scaled
        diff = wm.decoder(RSSM.feat(post)) - target  # (B, T, D)
    d = diff.shape[-1]
    per_object = torch.arange(d - PROPRIO) % OBJECT_WIDTH  # (D - 8,)
    groups = {"arm": torch.arange(d) < PROPRIO,
              "cube_position": torch.cat([torch.zeros(PROPRIO, dtype=torch.bool), per_object < POSITION_WIDTH]),
              "cube_orientation": torch.cat([torch.zeros(PROPRIO, dtype=torch.bool), per_object >= POSITION_WIDTH])}
    nats = 0.5 * diff.pow(2).reshape(-1, d).mean(0)  # (D,)
    raw = (diff / wm.scale).abs().reshape(-1, d)  # (B*T, D), in m or rad
    out: dict[str, float] = {}
    for name, mask in groups.items():
        out[f"{name}_nats"] = float(nats[mask].sum())
        out[f"{name}_error"] = float(raw[:, mask].median())
    return out
