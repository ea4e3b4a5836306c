"""LEXA's part of a method: the explorer's reward terms with their weights, built into LEXA's own config.

The trainer hands a :class:`poel_core.agent.MethodChoice` to the record's
``method``; LEXA writes the terms into ``agent.explorer.rewards``, sizes the
reward heads from its world model, and records each term's declared option
defaults, so that ``--set agent.explorer.reward_options.<term>.<option>=V``
can change them and ``run.json`` records them.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from poel_core.agent import MethodChoice
from poel_core.errors import UnknownBackendError
from poel_core.registry import get_registry

#: Reward-head terms sized from the world model (a head as wide as its features' MLPs, at most 256).
HEAD_TERMS = ("purpose_proximity", "purpose_lifting", "env_change")


def declared_defaults(term: str) -> dict[str, Any]:
    """The defaults of the options reward ``term`` declares in its record (``{}`` when it is not installed).

    A missing plugin is reported when the agent builds the term, not here.
    """
    try:
        backend = get_registry().get("reward", term)
    except UnknownBackendError:
        return {}
    return {o.name: o.default for o in backend.options if o.default is not None}


def with_method(config: Mapping[str, Any], choice: MethodChoice) -> dict[str, Any]:
    """A copy of ``config`` whose explorer sums ``choice.rewards`` (term -> weight)."""
    out = copy.deepcopy(dict(config))
    explorer = out["agent"]["explorer"]
    explorer["rewards"] = dict(choice.rewards)
    options = explorer.setdefault("reward_options", {})
    units = int(out["agent"].get("model", {}).get("units", 128))
    for term in choice.rewards:
        if term in HEAD_TERMS:
            options.setdefault(term, {"units": min(units, 256), "layers": 2})
        for key, value in declared_defaults(term).items():
            options.setdefault(term, {}).setdefault(key, value)
    return out
