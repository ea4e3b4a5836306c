"""What an intrinsic-reward term offers to the explorer's weighted sum.

The agent builds each term with ``create("reward", name, feature_dim=F,
stoch_dim=S, action_dim=A, device=..., **options)`` and uses it twice:

* in imagination, ``term(batch, context)`` scores torch batches with a
  leading (H, N) axis (``features`` (H, N, F), ``action`` (H, N, A)) as
  (H, N), differentiable in ``features`` for a learned term;
* on real replay batches, ``term.train_step(batch, context)`` fits a learned
  term: ``features`` (B, T, F) and ``stoch`` (B, T, S) (the detached
  posterior), ``action[:, t]`` (the action that led to observation t, zero at
  a start) and the ground truth ``ee_position`` (B, T, 3),
  ``object_positions`` (B, T, N, 3) in the order of ``context.object_names``,
  ``initial_heights`` (B, T, N), ``is_first`` (B, T).

Ground-truth terms may also take numpy batches. ``**options`` come from
``agent.explorer.reward_options.<term>`` (the record's declared options, with defaults).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable


@dataclass
class RewardContext:
    """What a term may read besides the batch: the purpose-relevant names (empty for LEXA), the order of the
    ``object_positions`` axis, heights at the episode start, and ``extra`` (anything a later stage adds)."""

    relevant: Sequence[str] = ()
    object_names: Sequence[str] = ()
    initial_heights: Mapping[str, float] = field(default_factory=dict)
    extra: Mapping[str, Any] = field(default_factory=dict)


@runtime_checkable
class RewardTerm(Protocol):
    """A term: ``needs`` the batch keys it reads; ``learned`` whether ``train_step`` trains parameters."""

    name: str
    needs: frozenset[str]
    learned: bool

    def __call__(self, batch: Mapping[str, Any], context: RewardContext) -> Any:
        """Reward with the batch's leading shape: (B,) or (H, N)."""


@runtime_checkable
class LearnedRewardTerm(RewardTerm, Protocol):
    """A term with its own model, trained on real replay batches and checkpointed."""

    def train_step(self, batch: Mapping[str, Any], context: RewardContext) -> dict[str, float]:
        """One optimiser step on a real (B, T) batch; returns scalar metrics named ``<name>/<metric>``."""

    def checkpoint(self) -> dict[str, Any]:
        """Parameters and optimiser state as nested numpy arrays and JSON values."""

    def restore(self, state: Mapping[str, Any]) -> None:
        """Inverse of :meth:`checkpoint` (exact)."""
