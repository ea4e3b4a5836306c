"""POEL, ALAN* and LEXA as configurations of one agent, plus the run callbacks they need.

A method is only two choices (the paper's comparison): which intrinsic-reward
terms the explorer sums, and where episodes start. The trainer sets the start
(``env.init``); the agent receives the method as a
:class:`poel_core.agent.MethodChoice` through its record's ``method`` and
builds its own config from it (the trainer never edits an agent's section). Everything else (world
model, achiever, schedule) is shared, so differences in results come from
those choices alone.

=====================  =====================================================  ==============
method                 explorer reward (equal weights)                          episode start
=====================  =====================================================  ==============
``lexa``               disagreement                                             home
``alan``               disagreement + env_change                                near_detected
``poel``               disagreement + purpose_proximity + purpose_lifting       near_relevant
``poel_rewards_only``  disagreement + purpose_proximity + purpose_lifting       home
``poel_starts_only``   disagreement                                             near_relevant
=====================  =====================================================  ==============

The last two are POEL's ablations: each keeps one of POEL's two changes to
LEXA and drops the other, so a gain of ``poel`` over ``lexa`` can be
attributed to the rewards, the starts, or both. Both need a purpose (the
rewards to pick their objects, the starts to pick where episodes begin).
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from poel_core.config import apply_overrides
from poel_core.errors import ConfigError
from poel_core.hookspecs import hookimpl


@dataclass(frozen=True)
class Method:
    """One row of the table above; ``purpose`` says whether the method needs one."""

    name: str
    rewards: Mapping[str, float]
    init: str
    purpose: bool
    description: str


METHODS: dict[str, Method] = {
    "lexa": Method("lexa", {"disagreement": 1.0}, "home", False, "LEXA: disagreement only, episodes from home"),
    "alan": Method("alan", {"disagreement": 1.0, "env_change": 1.0}, "near_detected", False,
                   "ALAN*: disagreement + environment change, episodes near any detected object"),
    "poel": Method("poel", {"disagreement": 1.0, "purpose_proximity": 1.0, "purpose_lifting": 1.0},
                   "near_relevant", True, "POEL: disagreement + proximity + lifting, episodes near relevant objects"),
    "poel_rewards_only": Method("poel_rewards_only",
                                {"disagreement": 1.0, "purpose_proximity": 1.0, "purpose_lifting": 1.0}, "home", True,
                                "POEL ablation: POEL's three reward terms, episodes from home (LEXA's start)"),
    "poel_starts_only": Method("poel_starts_only", {"disagreement": 1.0}, "near_relevant", True,
                               "POEL ablation: LEXA's disagreement reward, episodes near relevant objects"),
}

def get_method(name: str) -> Method:
    if name not in METHODS:
        raise ConfigError(f"unknown method {name!r}", f"choose one of: {', '.join(METHODS)}")
    return METHODS[name]


def apply_method(cfg: Mapping[str, Any], method: str, purpose: str = "", agent: str = "lexa") -> dict[str, Any]:
    """A copy of ``cfg`` with the method's episode start, the agent's part of it, and a ``method`` section.

    The agent backend ``agent`` builds its part from the method (its
    record's ``method``); agents without one (``random``) keep their config
    but still get the episode start, so a baseline can be run under any
    method's starts.
    """
    from poel_core.agent import MethodChoice
    from poel_core.registry import get_registry

    m = get_method(method)
    out = copy.deepcopy(dict(cfg))
    out["env"]["init"] = m.init
    build = get_registry().get("agent", agent).method
    if build is not None:
        out = dict(build(out, MethodChoice(m.name, dict(m.rewards), m.init)))
    out["method"] = {"name": m.name, "purpose": purpose if m.purpose else "", "detector": "", "interpreter": "",
                     "relevant": [], "detected": []}
    return out


def resolve(agent: str, preset: str, method: str | None, overrides: Iterable[str] = (), purpose: str = "") -> dict:
    """Preset -> method -> ``--set`` overrides -> checks: the config of one run."""
    from .run.config import agent_presets, validate

    presets = agent_presets(agent)
    if preset not in presets:
        raise ConfigError(f"agent {agent!r} has no preset {preset!r}", f"choose one of: {', '.join(presets)}")
    cfg = presets[preset] if method is None else apply_method(presets[preset], method, purpose, agent)
    cfg = apply_overrides(cfg, list(overrides))
    validate(cfg)
    return cfg


# ---------------------------------------------------------------- run callbacks (run hooks, see hookspecs)
class InitialPositions:
    """Adds ``initial_positions`` (N, 3), the objects' positions at the episode start, to every replay step."""

    def __init__(self, names: Sequence[str]) -> None:
        self.names = list(names)
        self.start: np.ndarray | None = None

    @hookimpl
    def poel_step_fields(self, info: Mapping[str, Any]) -> dict[str, np.ndarray]:
        if info["t"] == 0 or self.start is None:
            self.start = np.stack([info["object_positions"][n] for n in self.names]).astype(np.float32)
        return {"initial_positions": self.start.copy()}


class FocusMetrics:
    """What the explorer spends its time on, per object.

    For every explorer step: whether the end effector is within the proximity
    radius (``near``), whether it is within ``touch`` metres of the object's
    centre (a contact proxy: the gripper closes around a 5 cm cube at about
    that distance), and whether a lift started (the lifting label turned on).
    Logged as fractions of explorer steps (``lifts`` as a count) since the
    start of this process and for the latest episode.
    """

    def __init__(self, names: Sequence[str], touch: float = 0.06) -> None:
        self.names = list(names)
        self.touch = touch
        self.total = {k: np.zeros(len(names)) for k in ("near", "touch", "lifts")}
        self.episode = {k: np.zeros(len(names)) for k in ("near", "touch", "lifts")}
        self.steps = 0
        self.episode_steps = 0
        self._lifted = np.zeros(len(names), dtype=bool)

    @hookimpl
    def poel_step_fields(self, info: Mapping[str, Any], plan: Any) -> dict[str, np.ndarray]:
        labels = info["labels"]
        lifted = np.array([labels[n]["lifting"] for n in self.names])
        if info["t"] == 0:
            self._lifted = lifted
            return {}
        if getattr(plan, "mode", "explore") == "explore":
            ee = np.asarray(info["ee_position"])
            near = np.array([labels[n]["proximity"] for n in self.names], dtype=float)
            dist = np.array([np.linalg.norm(ee - info["object_positions"][n]) for n in self.names])
            for key, value in (("near", near), ("touch", (dist <= self.touch).astype(float)),
                               ("lifts", (lifted & ~self._lifted).astype(float))):
                self.total[key] += value
                self.episode[key] += value
            self.steps += 1
            self.episode_steps += 1
        self._lifted = lifted
        return {}

    @hookimpl
    def poel_episode_end(self) -> dict[str, float]:
        out: dict[str, float] = {}
        if self.episode_steps:
            for i, n in enumerate(self.names):
                out[f"focus/{n}/near"] = self.total["near"][i] / max(self.steps, 1)
                out[f"focus/{n}/touch"] = self.total["touch"][i] / max(self.steps, 1)
                out[f"focus/{n}/lifts"] = float(self.total["lifts"][i])
                out[f"focus/{n}/near_episode"] = self.episode["near"][i] / self.episode_steps
        out["focus/explorer_steps"] = float(self.steps)
        self.episode = {k: np.zeros(len(self.names)) for k in self.episode}
        self.episode_steps = 0
        return out
