"""What an intrinsic-reward term offers to the explorer.

A term sees a batch of transitions and returns one reward per transition.
Terms are summed with weights by the agent (the paper: disagreement +
proximity + lifting); learned terms (ensemble disagreement) also train.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np


@dataclass
class RewardContext:
    """What a term may read besides the batch: the relevant objects and the scene."""

    relevant: Sequence[str] = ()
    initial_heights: Mapping[str, float] = field(default_factory=dict)
    extra: Mapping[str, Any] = field(default_factory=dict)


@runtime_checkable
class RewardTerm(Protocol):
    """``batch`` holds arrays with a leading (B,) or (T, B) axis; the result has that shape.

    Ground-truth terms read ``batch["ee_position"]`` (..., 3) and
    ``batch["objects"]`` (..., N, 3) in the order of ``batch_names``;
    learned terms read ``batch["features"]`` (..., F) and ``batch["action"]``.
    """

    name: str
    needs: frozenset[str]

    def __call__(self, batch: Mapping[str, Any], context: RewardContext) -> np.ndarray: ...
