"""What an intrinsic-reward term offers to the explorer.

The explorer's reward is a weighted sum of terms created by name from the
registry's ``reward`` kind (LEXA: disagreement; POEL: + proximity + lifting;
ALAN*: + environment change). The agent builds each term with
``create("reward", name, feature_dim=F, stoch_dim=S, action_dim=A,
device=..., **options)`` and uses it in two places:

* in imagination, ``term(batch, context)`` scores imagined states: ``batch``
  holds torch tensors with a leading (H, N) axis (``features`` (H, N, F),
  ``action`` (H, N, A)), the result is (H, N) and, for a learned term, stays
  differentiable with respect to ``features`` (the actor learns through it);
* on real replay batches, ``term.train_step(batch, context)`` fits a learned
  term: ``features`` (B, T, F) and ``stoch`` (B, T, S) are the world model's
  posterior (detached), ``action[:, t]`` is the action that led to
  observation t (zero at an episode start), and the replay's ground-truth
  fields ride along: ``ee_position`` (B, T, 3), ``object_positions`` (B, T, N, 3) in
  the order of ``context.object_names``, ``initial_heights`` (B, T, N),
  ``is_first`` (B, T). Label heads (proximity, lifting) compute their labels
  from those fields and train on (features, labels) pairs.

Terms that read only ground truth may also be called on numpy batches; the
result then is a numpy array of the batch's leading shape.

A term's own options (``**options`` above) come from the agent's config,
``agent.explorer.reward_options.<term>``; those the record declares
(``RewardBackend(..., options=(Option("soft", bool, False, "..."),))``) are
written there with their defaults by the method, so ``poel plugins`` lists
them and ``--set agent.explorer.reward_options.<term>.<name>=VALUE`` changes them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable


@dataclass
class RewardContext:
    """What a term may read besides the batch.

    ``relevant``: the purpose-relevant object names (empty for LEXA);
    ``object_names``: the order of the ``object_positions`` axis in batches;
    ``initial_heights``: object heights at the episode start (for lifting);
    ``extra``: anything a later stage adds (detections, the interpretation).
    """

    relevant: Sequence[str] = ()
    object_names: Sequence[str] = ()
    initial_heights: Mapping[str, float] = field(default_factory=dict)
    extra: Mapping[str, Any] = field(default_factory=dict)


@runtime_checkable
class RewardTerm(Protocol):
    """A term of the explorer's reward.

    ``needs`` names the batch keys it reads (e.g. {"features"} or
    {"ee_position", "object_positions"}); ``learned`` says whether it has parameters
    trained by ``train_step`` (and saved by ``checkpoint``).
    """

    name: str
    needs: frozenset[str]
    learned: bool

    def __call__(self, batch: Mapping[str, Any], context: RewardContext) -> Any:
        """Reward with the batch's leading shape: (B,) or (H, N)."""
        ...


@runtime_checkable
class LearnedRewardTerm(RewardTerm, Protocol):
    """A term with its own model, trained on real replay batches and checkpointed."""

    def train_step(self, batch: Mapping[str, Any], context: RewardContext) -> dict[str, float]:
        """One optimiser step on a real (B, T) batch; returns scalar metrics named ``<name>/<metric>``."""
        ...

    def checkpoint(self) -> dict[str, Any]:
        """Parameters and optimiser state as nested numpy arrays and JSON values."""
        ...

    def restore(self, state: Mapping[str, Any]) -> None:
        """Inverse of :meth:`checkpoint` (exact)."""
        ...
