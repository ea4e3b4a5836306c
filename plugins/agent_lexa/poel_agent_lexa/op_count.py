"""Count the ATen operations a call dispatches, forward and backward.

The ``cpu`` preset's update is bound by the number of small operations, not
by arithmetic (docs/results/bench-agent.md), so the count is the measure of
its cost that does not depend on the machine's load: a change that removes
operations shows it here even while other jobs make wall-clock timings
unreadable. Counted at the dispatcher, below autograd, so the backward
pass's operations are included and views count like any other call.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from typing import Any

from torch.utils._python_dispatch import TorchDispatchMode


class OpCounter(TorchDispatchMode):
    """While active, counts every dispatched ATen operation by name (``counts``)."""

    def __init__(self) -> None:
        super().__init__()
        self.counts: Counter[str] = Counter()

    def __torch_dispatch__(self, func: Any, types: Any, args: tuple = (), kwargs: dict | None = None) -> Any:
        self.counts[str(func.overloadpacket)] += 1
        return func(*args, **(kwargs or {}))

    @property
    def total(self) -> int:
        return sum(self.counts.values())


def count_ops(fn: Callable[[], Any]) -> tuple[int, Any]:
    """(number of ATen operations ``fn()`` dispatched, its return value)."""
    counter = OpCounter()
    with counter:
        out = fn()
    return counter.total, out
