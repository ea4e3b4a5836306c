"""Entry point: the ``purpose_proximity``, ``purpose_lifting`` and ``env_change`` reward terms."""

from __future__ import annotations

from poel_core import RewardBackend, hookimpl
from poel_core.records import Option

#: The purpose heads' own options; a method writes these defaults into the agent's config
#: (``agent.explorer.reward_options.<term>``), so ``--set`` can change them per run.
HEAD_OPTIONS = (
    Option("soft", bool, False, "reward the head's probability instead of its thresholded label"),
    Option("balance", float, 10.0, "cap on the weight of the rare positive labels in the head's loss "
           "(1 keeps the probability calibrated)"),
)


def _proximity(**options):
    from .purpose import PurposeHead

    return PurposeHead("purpose_proximity", **options)


def _lifting(**options):
    from .purpose import PurposeHead

    return PurposeHead("purpose_lifting", **options)


def _env_change(**options):
    from .change import EnvChange

    return EnvChange(**options)


@hookimpl
def poel_rewards():
    return [
        RewardBackend("purpose_proximity", _proximity,
                      "POEL: 1 when a head on the features says the gripper is within 15 cm of a relevant object",
                      {"learned", "binary", "purpose"}, HEAD_OPTIONS),
        RewardBackend("purpose_lifting", _lifting,
                      "POEL: 1 when a head on the features says a relevant object is raised 5 cm",
                      {"learned", "binary", "purpose"}, HEAD_OPTIONS),
        RewardBackend("env_change", _env_change,
                      "ALAN*: predicted displacement of the objects since the episode start (robot excluded)",
                      {"learned", "differentiable", "needs_initial_positions"}),
    ]
