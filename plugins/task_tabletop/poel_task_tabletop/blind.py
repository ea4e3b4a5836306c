"""The blind posture move: which goals the arm's pose alone achieves, without aiming at a cube.

Why: an achiever rewarded for matching a goal state first matches the arm
(most of the state), and a pushing goal's posture puts the gripper just
behind the cube's target. If the straight joint-space move from home to
that posture happens to sweep the cube onto its target, the goal is solved
without ever aiming at the cube, and a method's success on it says little
about pushing. The goal suite mirrors the two cubes' goals in the table's
layout, but the gripper's fingers sit off the tool axis, so the arm's
sweeps are not mirror images: this move tells which goals are such
shortcuts, on any simulator backend.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from poel_core.state import SimState

from .env import TabletopEnv
from .goals import Goal
from .scripted import ScriptedController, Waypoint

#: Tolerance (rad) at which the move counts as at the goal's posture; it then holds there.
POSTURE_TOL = 0.01


@dataclass(frozen=True)
class BlindOutcome:
    """One goal's episode under the blind move, scored by the goal's own success test."""

    goal: str
    category: str
    object: str | None
    success: bool
    cube_moved_m: float | None  # the goal's cube, start to end, in the table plane
    closest_hand_m: float | None  # the end effector's closest approach to that cube
    final_to_target_m: float | None  # pushing goals: the cube's end distance to its target


def blind_attempt(env: TabletopEnv, goal: Goal, seed: int = 0) -> BlindOutcome:
    """Reset, move every free joint straight to the goal's posture at full speed, hold, and score the end."""
    env.reset(seed=seed)
    state = env.sim.get_state()
    cube0 = np.array(state.position(goal.object)) if goal.object else None
    # one joint waypoint that never ends early: the move holds the posture for the rest of the episode
    plan = [Waypoint("joints", np.array(goal.joints, dtype=float), goal.gripper, tol=POSTURE_TOL,
                     max_steps=env.episode_length, hold=env.episode_length, label="blind")]
    controller = ScriptedController(env, plan)
    controller.start(state)
    closest = np.inf
    truncated = False
    while not truncated:
        _, _, _, truncated, info = env.step(controller.act(state))
        state = SimState.from_dict(info["state"])
        if cube0 is not None:
            closest = min(closest, float(np.linalg.norm(np.asarray(state.ee_position) - state.position(goal.object))))
    moved = closest_m = to_target = None
    if cube0 is not None:
        cube1 = np.array(state.position(goal.object))
        moved, closest_m = float(np.linalg.norm(cube1[:2] - cube0[:2])), closest
        if goal.target_xy is not None:
            to_target = float(np.linalg.norm(cube1[:2] - np.asarray(goal.target_xy, dtype=float)))
    return BlindOutcome(goal.name, goal.category, goal.object, goal.success(state, env.scene), moved, closest_m,
                        to_target)
