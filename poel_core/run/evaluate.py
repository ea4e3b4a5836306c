"""Goal evaluation: the achiever on the 24 goals, scored at the final step of each episode.

The goal is shown as an observation of the goal's target state (an image in
``pixels`` mode, proprioception and object poses in ``state`` mode), taken by
putting the simulator in that state; the episode then starts from the arm's
home pose. Success is the core's ground-truth test on the final state (the
LEXA metric), averaged per goal, then per category and per colour.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..goals import CATEGORIES, Goal, goal_suite
from ..state import SimState


def goal_observation(env: Any, goal: Goal) -> dict[str, np.ndarray]:
    """The observation the env gives in the goal's target state."""
    obs, _ = env.reset(options={"init": "state", "state": goal.target_state(env.scene)})
    return {k: np.array(v) for k, v in obs.items()}


def run_goal_episode(env: Any, agent: Any, goal: Goal, goal_obs: Mapping[str, np.ndarray], seed: int,
                     action_repeat: int = 1, start: str | None = None) -> bool:
    """One evaluation episode; True when the final state achieves ``goal``.

    ``start``: None for the arm's home pose (the goal suite's start), or an
    object name for a start near it (to measure what near-object starts,
    POEL's and ALAN*'s training starts, do to the achiever).
    """
    obs, info = env.reset(seed=seed, options={"init": "near", "object": start} if start else None)
    state = None
    for _ in range(env.episode_length):
        action, state = agent.act(obs, state, mode="eval", goal=goal_obs)
        for _ in range(action_repeat):
            obs, _, _, truncated, info = env.step(action)
            if truncated:
                break
        if truncated:
            break
    return bool(goal.success(SimState.from_dict(info["state"]), env.scene))


def group_of(goal: Goal) -> str:
    """``posture`` or ``<category>/<colour>`` (reaching, pushing and pick-and-place per cube colour)."""
    if goal.object is None:
        return goal.category
    return f"{goal.category}/{goal.object.split('_')[0]}"


def summarise(per_goal: Mapping[str, float], goals: Sequence[Goal]) -> dict[str, float]:
    """Mean success per category and per category x colour."""
    out: dict[str, float] = {}
    by_name = {g.name: g for g in goals}
    groups: dict[str, list[float]] = {}
    for name, value in per_goal.items():
        g = by_name[name]
        groups.setdefault(g.category, []).append(value)
        if g.object is not None:
            groups.setdefault(group_of(g), []).append(value)
    order = [k for c in CATEGORIES for k in [c] + sorted(g for g in groups if g.startswith(c + "/"))]
    for key in order:
        if key in groups:
            out[key] = float(np.mean(groups[key]))
    out["all"] = float(np.mean(list(per_goal.values()))) if per_goal else 0.0
    return out


def select_goals(scene: Any, names: Iterable[str] = ()) -> list[Goal]:
    """The goals of the suite named in ``names`` (all when empty); a name that is no goal is an error."""
    if isinstance(names, str):
        raise ConfigError(f"run.eval_goals is the string {names!r}, not a list of goal names",
                          'write a JSON list, e.g. run.eval_goals=["posture_home","reach_blue"]')
    wanted = set(names)
    suite = goal_suite(scene)
    unknown = sorted(wanted - {g.name for g in suite})
    if unknown:
        raise ConfigError(f"unknown goals in run.eval_goals: {', '.join(unknown)}",
                          "'poel goals list' names the 24 goals")
    return [g for g in suite if not wanted or g.name in wanted]


def evaluate(env: Any, agent: Any, episodes: int = 1, names: Iterable[str] = (), seed: int = 0,
             action_repeat: int = 1, start: str | None = None) -> dict[str, Any]:
    """Success per goal (mean over ``episodes``) and per category; ``names`` limits the goals.

    ``start``: see :func:`run_goal_episode` (None: from home, as the goal suite assumes).
    """
    goals = select_goals(env.scene, names)
    per_goal: dict[str, float] = {}
    for i, goal in enumerate(goals):
        goal_obs = goal_observation(env, goal)
        wins = [run_goal_episode(env, agent, goal, goal_obs, seed=seed + 1000 * i + k, action_repeat=action_repeat,
                                 start=start) for k in range(episodes)]
        per_goal[goal.name] = float(np.mean(wins))
    return {"episodes": episodes, "start": start or "home", "goals": per_goal,
            "categories": summarise(per_goal, goals)}
