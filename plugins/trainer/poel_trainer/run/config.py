"""Run configurations: the schedule every agent shares, plus the agent's own section.

A preset is plain data: ``env`` (observation mode, episode length, episode
start), ``run`` (prefill, update and evaluation schedule), ``replay``
(capacity, batch shape, the share of windows around an object's move) and ``agent`` (whatever the agent plugin reads).
Agent plugins build their presets from :func:`base_config` and publish them
in their record (``AgentBackend.presets``); ``--set key=value`` overrides any key.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping
from typing import Any

from poel_core.config import apply_overrides, flatten
from poel_core.errors import ConfigError

#: ``run.time_limit``: seconds of wall-clock time (summed over resumes) after which the run ends
#: at the next episode boundary with a final evaluation and checkpoint; 0 means no limit.

#: Episode starts (``env.init``): the arm's home pose, near a purpose-relevant
#: object, or near any detected object (the later two need object lists).
INIT_CHOICES = ("home", "near_relevant", "near_detected")

_BASE: dict[str, dict[str, Any]] = {
    "smoke": {
        "env": {"obs_mode": "state", "episode_length": 20, "action_repeat": 1, "init": "home"},
        "run": {"steps": 60, "prefill": 40, "pretrain": 2, "train_every": 10, "eval_every": 0, "eval_episodes": 1,
                "eval_goals": [], "checkpoint_every": 40, "log_every": 20,
                "keep_checkpoints": 2, "keep_every": 0, "time_limit": 0},
        "replay": {"capacity": 100_000, "on_disk": False, "batch": 4, "length": 10, "moving": 0.0},
    },
    # cpu: one 32 x 24 update every 10 env steps: LEXA's replay ratio (replayed steps per env step) with
    # half its gradient steps. An update is bound by the number of small operations, not by the rows,
    # so with the fast path the whole loop runs 1.75x faster than the reference at LEXA's one 16 x 24
    # update every 5 steps (idle machine, docs/results/bench-agent.md); over four
    # 100,000-step LEXA runs it ended at posture 0.92 and reaching 0.38 (mean), where the one run of the
    # older schedule ended at 1.00 and 0.33 (docs/results/bench-agent.md). The older schedule stays one
    # option away: --set run.train_every=5 --set replay.batch=16. Evaluations: 3 episodes per goal
    # every 10,000 steps.
    "cpu": {
        "env": {"obs_mode": "state", "episode_length": 50, "action_repeat": 1, "init": "home"},
        "run": {"steps": 100_000, "prefill": 1000, "pretrain": 100, "train_every": 10, "eval_every": 10_000,
                "eval_episodes": 3, "eval_goals": [], "checkpoint_every": 2000, "log_every": 250,
                "keep_checkpoints": 2, "keep_every": 0, "time_limit": 0},
        "replay": {"capacity": 1_000_000, "on_disk": False, "batch": 32, "length": 24, "moving": 0.0},
    },
    "paper": {
        "env": {"obs_mode": "pixels", "episode_length": 150, "action_repeat": 1, "init": "home"},
        "run": {"steps": 1_000_000, "prefill": 2500, "pretrain": 100, "train_every": 5, "eval_every": 50_000,
                "eval_episodes": 1, "eval_goals": [], "checkpoint_every": 10_000, "log_every": 1000,
                "keep_checkpoints": 2, "keep_every": 0, "time_limit": 0},
        "replay": {"capacity": 1_000_000, "on_disk": False, "batch": 45, "length": 50, "moving": 0.0},
    },
}


def base_config(preset: str) -> dict[str, Any]:
    """The shared sections of preset ``smoke``, ``cpu`` or ``paper`` (a fresh copy)."""
    if preset not in _BASE:
        raise ConfigError(f"unknown preset {preset!r}", f"choose one of: {', '.join(_BASE)}")
    return copy.deepcopy(_BASE[preset]) | {"agent": {}}


def merge(base: Mapping[str, Any], extra: Mapping[str, Any]) -> dict[str, Any]:
    """Deep merge: ``extra``'s leaves replace ``base``'s (a fresh copy)."""
    out = copy.deepcopy(dict(base))
    for k, v in extra.items():
        out[k] = merge(out[k], v) if isinstance(v, Mapping) and isinstance(out.get(k), Mapping) else copy.deepcopy(v)
    return out


def agent_presets(agent: str) -> Mapping[str, dict[str, Any]]:
    """The presets an agent backend declares in its record (``AgentBackend.presets``)."""
    from poel_core.registry import get_registry

    presets = get_registry().get("agent", agent).presets
    if not presets:
        raise ConfigError(f"agent {agent!r} declares no presets", "its AgentBackend record needs presets={...}")
    return presets


def resolve_config(agent: str, preset: str, overrides: Iterable[str] = ()) -> dict[str, Any]:
    """Preset of ``agent`` with ``key=value`` overrides applied and checked."""
    presets = agent_presets(agent)
    if preset not in presets:
        raise ConfigError(f"agent {agent!r} has no preset {preset!r}", f"choose one of: {', '.join(presets)}")
    cfg = apply_overrides(presets[preset], list(overrides))
    validate(cfg)
    return cfg


def with_added_keys(agent: str, cfg: Mapping[str, Any]) -> dict[str, Any]:
    """A recorded run's config plus the keys its agent's presets gained since, at their default (a fresh copy).

    A key added to a preset keeps the old behaviour as its default, so the
    old run's config means the same with it, and ``--set`` can then reach
    the new key (``replay.moving`` on a run recorded before it existed).
    Keys whose default differs between presets are left out.
    """
    out = copy.deepcopy(dict(cfg))
    have = flatten(out)
    flats = [flatten(p) for p in agent_presets(agent).values()]
    for key, value in flats[0].items():
        if key not in have and all(key in f and f[key] == value for f in flats[1:]):
            node = out
            *parents, leaf = key.split(".")
            for part in parents:
                node = node.setdefault(part, {})
            node[leaf] = copy.deepcopy(value)
    return out


def validate(cfg: Mapping[str, Any]) -> None:
    """Cross-key checks that a typo-free config can still fail."""
    env, run, replay = cfg["env"], cfg["run"], cfg["replay"]
    if env["init"] not in INIT_CHOICES:
        raise ConfigError(f"env.init {env['init']!r} is not valid", f"choose one of: {', '.join(INIT_CHOICES)}")
    if replay["length"] > env["episode_length"] + 1:
        raise ConfigError(
            f"replay.length {replay['length']} is longer than an episode ({env['episode_length']} steps + reset)",
            "lower replay.length or raise env.episode_length",
        )
    if run["prefill"] < env["episode_length"]:
        raise ConfigError("run.prefill must cover at least one episode", f"set run.prefill>={env['episode_length']}")
    for key in ("steps", "train_every", "checkpoint_every", "log_every", "eval_episodes", "keep_checkpoints"):
        if run[key] <= 0:
            raise ConfigError(f"run.{key} must be positive, got {run[key]}", f"set run.{key}=<a positive number>")
    for key in ("prefill", "pretrain", "eval_every", "time_limit", "keep_every"):
        if run[key] < 0:
            raise ConfigError(f"run.{key} must not be negative, got {run[key]}", f"set run.{key}=0 or more")
    if replay["batch"] < 1:
        raise ConfigError(f"replay.batch must be at least 1, got {replay['batch']}", "set replay.batch=16, say")
    if replay["length"] < 2:
        raise ConfigError(f"replay.length must be at least 2 (a step and its successor), got {replay['length']}",
                          "set replay.length=24, say")
    if not 0.0 <= replay.get("moving", 0.0) <= 1.0:
        raise ConfigError(f"replay.moving must be a fraction in [0, 1], got {replay['moving']}",
                          "set replay.moving=0.25 (a quarter of each batch around a cube's move), or 0 for uniform")
    if replay["capacity"] < replay["length"]:
        raise ConfigError(f"replay.capacity {replay['capacity']} holds less than one window", "raise replay.capacity")


def differences(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """Human-readable differences between two nested configs, one per key."""
    a, b = flatten(old), flatten(new)
    out = []
    for key in sorted(set(a) | set(b)):
        if key not in b:
            out.append(f"{key}: {a[key]!r} -> (absent)")
        elif key not in a:
            out.append(f"{key}: (absent) -> {b[key]!r}")
        elif _norm(a[key]) != _norm(b[key]):
            out.append(f"{key}: {a[key]!r} -> {b[key]!r}")
    return out


def _norm(v: Any) -> Any:
    return list(v) if isinstance(v, tuple) else v
