"""Entry point of the ``disagreement`` reward plugin."""

from __future__ import annotations

from poel_core import RewardBackend, hookimpl


def _make(**options):
    from .ensemble import Disagreement

    return Disagreement(**options)


@hookimpl
def poel_rewards():
    return [RewardBackend("disagreement", _make, "Plan2Explore ensemble disagreement (log std of K heads)",
                          {"learned", "differentiable", "torch"})]
