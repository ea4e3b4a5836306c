"""Goal evaluation: the achiever on the 24 goals, scored at the final step of each episode.

The goal is shown as an observation of the goal's target state (an image in
``pixels`` mode, proprioception and object poses in ``state`` mode), taken by
putting the simulator in that state; the episode then starts from the arm's
home pose. Success is the task's ground-truth test on the final state (the
LEXA metric), averaged per goal, then per category and per colour. Where the
task's goals offer ``distance(state, scene)`` (how far the final state is from
the goal, in the quantity the success test thresholds), its mean per goal and
per group is recorded beside the success (with, per goal, the distance at the
start and the closest on the way): a binary outcome per goal cannot tell a near
miss from an arm that went elsewhere, nor an arm that started at the goal and
left it from one that never got there.

Frames are rendered only when a :class:`Recorder` asks for them: the
evaluation itself runs in the config's observation mode (``state`` for
speed), and a recorder gets, per episode, the goal image, the final frame
and, for the episodes it wants filmed, every frame (the simulator's
``render`` at the recorder's size; rendering never steps the physics, so
results are the same with or without one).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from poel_core.errors import ConfigError
from poel_core.state import SimState
from poel_core.task import get_task

#: A goal of the task (see :mod:`poel_core.task`): ``name``, ``category``, ``object``, ``target_state``, ``success``.
Goal = Any


@dataclass
class EpisodeMedia:
    """What a recorder receives for one evaluation episode."""

    goal: str
    category: str
    episode: int
    success: bool
    goal_image: np.ndarray  # (H, W, 3) uint8: the scene in the goal's target state
    frames: np.ndarray  # (T, H, W, 3) uint8: every frame from the start (T = steps + 1), or only the final one


class Recorder(Protocol):
    """Asks for frames of chosen evaluation episodes and receives them."""

    size: int | None  # frame side in pixels (None: the scene camera's)

    def film(self, goal_index: int, goal: Goal, episode: int) -> bool:
        """True to receive every frame of this episode (otherwise only its final frame)."""
        ...

    def add(self, media: EpisodeMedia) -> None: ...


def render_frame(env: Any, size: int | None = None) -> np.ndarray:
    """The scene camera's RGB image (H, W, 3) uint8, through the simulator (any observation mode)."""
    return np.array(env.sim.render(size, size).rgb, dtype=np.uint8)


def goal_observation(env: Any, goal: Goal) -> dict[str, np.ndarray]:
    """The observation the env gives in the goal's target state."""
    obs, _ = env.reset(options={"init": "state", "state": goal.target_state(env.scene)})
    return {k: np.array(v) for k, v in obs.items()}


def run_goal_episode(env: Any, agent: Any, goal: Goal, goal_obs: Mapping[str, np.ndarray], seed: int,
                     action_repeat: int = 1, start: str | None = None, frames: list[np.ndarray] | None = None,
                     film: bool = False, size: int | None = None) -> list[SimState]:
    """One evaluation episode; its ground-truth states, at the start and after each action (score the last).

    ``start``: None for the arm's home pose (the goal suite's start), or an
    object name for a start near it (to measure what near-object starts,
    POEL's and ALAN*'s training starts, do to the achiever). ``frames``: a
    list that receives rendered frames at ``size``: every frame after each
    action (and the first) when ``film``, else only the final one.
    """
    obs, info = env.reset(seed=seed, options={"init": "near", "object": start} if start else None)
    states = [SimState.from_dict(info["state"])]
    if frames is not None and film:
        frames.append(render_frame(env, size))
    state = None
    for _ in range(env.episode_length):
        action, state = agent.act(obs, state, mode="eval", goal=goal_obs)
        for _ in range(action_repeat):
            obs, _, _, truncated, info = env.step(action)
            if truncated:
                break
        states.append(SimState.from_dict(info["state"]))
        if frames is not None and film:
            frames.append(render_frame(env, size))
        if truncated:
            break
    if frames is not None and not film:
        frames.append(render_frame(env, size))
    return states


def group_of(goal: Goal) -> str:
    """``posture`` or ``<category>/<colour>`` (reaching, pushing and pick-and-place per cube colour)."""
    if goal.object is None:
        return goal.category
    return f"{goal.category}/{goal.object.split('_')[0]}"


def summarise(per_goal: Mapping[str, float], goals: Sequence[Goal], task: Any = None) -> dict[str, float]:
    """Mean success per category and per category x colour, in ``task.categories`` order (None: the default task)."""
    out: dict[str, float] = {}
    by_name = {g.name: g for g in goals}
    groups: dict[str, list[float]] = {}
    for name, value in per_goal.items():
        g = by_name[name]
        groups.setdefault(g.category, []).append(value)
        if g.object is not None:
            groups.setdefault(group_of(g), []).append(value)
    categories = (task or get_task()).categories
    order = [k for c in categories for k in [c] + sorted(g for g in groups if g.startswith(c + "/"))]
    for key in order:
        if key in groups:
            out[key] = float(np.mean(groups[key]))
    out["all"] = float(np.mean(list(per_goal.values()))) if per_goal else 0.0
    return out


def select_goals(scene: Any, names: Iterable[str] = (), task: Any = None) -> list[Goal]:
    """The goals of ``task`` (None: the default task) named in ``names`` (all when empty); others are an error."""
    if isinstance(names, str):
        raise ConfigError(f"run.eval_goals is the string {names!r}, not a list of goal names",
                          'write a JSON list, e.g. run.eval_goals=["posture_home","reach_blue"]')
    wanted = set(names)
    suite = (task or get_task()).goals(scene)
    unknown = sorted(wanted - {g.name for g in suite})
    if unknown:
        raise ConfigError(f"unknown goals in run.eval_goals: {', '.join(unknown)}",
                          "'poel goals list' names the 24 goals")
    return [g for g in suite if not wanted or g.name in wanted]


def evaluate(env: Any, agent: Any, episodes: int = 1, names: Iterable[str] = (), seed: int = 0,
             action_repeat: int = 1, start: str | None = None, recorder: Recorder | None = None,
             task: Any = None) -> dict[str, Any]:
    """Success per goal (mean over ``episodes``) and per category on ``task``'s goals; ``names`` limits the goals.

    ``start``: see :func:`run_goal_episode` (None: from home, as the goal suite assumes).
    ``recorder``: receives the goal image and frames of every episode (see :class:`Recorder`).
    """
    goals = select_goals(env.scene, names, task)
    per_goal: dict[str, float] = {}
    # goal -> mean over episodes of the distance at the start, the closest on the way, and at the end
    distances: dict[str, dict[str, float]] = {"start": {}, "closest": {}, "final": {}, "arm": {}, "moved": {}}
    for i, goal in enumerate(goals):
        goal_obs = goal_observation(env, goal)
        goal_image = render_frame(env, recorder.size) if recorder is not None else None  # env is in the goal state
        # dists: (start, closest, final) per episode; arms: final arm error; moves: the goal cube's largest move
        wins, dists, arms, moves = [], [], [], []
        for k in range(episodes):
            frames: list[np.ndarray] | None = [] if recorder is not None else None
            film = recorder is not None and recorder.film(i, goal, k)
            states = run_goal_episode(env, agent, goal, goal_obs, seed=seed + 1000 * i + k,
                                      action_repeat=action_repeat, start=start, frames=frames, film=film,
                                      size=recorder.size if recorder else None)
            won = bool(goal.success(states[-1], env.scene))
            wins.append(won)
            if hasattr(goal, "distance"):
                d = [float(goal.distance(st, env.scene)) for st in states]
                dists.append((d[0], min(d), d[-1]))
            if hasattr(goal, "arm_distance"):
                arms.append(float(goal.arm_distance(states[-1], env.scene)))
            if goal.object is not None:
                moves.append(largest_move(states, goal.object))
            if recorder is not None:
                recorder.add(EpisodeMedia(goal.name, goal.category, k, won, goal_image, np.stack(frames)))
        per_goal[goal.name] = float(np.mean(wins))
        for j, key in enumerate(("start", "closest", "final") if dists else ()):
            distances[key][goal.name] = float(np.mean([d[j] for d in dists]))
        if arms:
            distances["arm"][goal.name] = float(np.mean(arms))
        if moves:
            distances["moved"][goal.name] = float(np.mean(moves))
    out = {"episodes": episodes, "start": start or "home", "goals": per_goal,
           "categories": summarise(per_goal, goals, task)}
    if distances["final"]:
        # mean distances per goal and per group; "all" would mix units (rad, m), so it is dropped
        out["distances"] = distances["final"]
        out["category_distances"] = {k: v for k, v in summarise(distances["final"], goals, task).items() if k != "all"}
        out["start_distances"] = distances["start"]
        out["closest_distances"] = distances["closest"]
    if distances["arm"]:
        # the final arm's error from the goal image's arm (rad), for every goal: did it match the arm only?
        out["arm_distances"] = distances["arm"]
        out["category_arm_distances"] = {k: v for k, v in summarise(distances["arm"], goals, task).items()
                                         if k != "all"}
    if distances["moved"]:
        # how far the goal's own cube got from where the episode started it (m): a reaching episode that
        # knocks its cube away fails however well the arm matches the goal image
        out["cube_moves"] = distances["moved"]
        out["category_cube_moves"] = {k: v for k, v in summarise(distances["moved"], goals, task).items()
                                      if k != "all"}
    return out


def largest_move(states: Sequence[SimState], cube: str) -> float:
    """The largest distance (m) of ``cube`` from its position in ``states[0]`` over the episode."""
    start = np.asarray(states[0].position(cube), dtype=float)
    return max(float(np.linalg.norm(np.asarray(st.position(cube), dtype=float) - start)) for st in states)
