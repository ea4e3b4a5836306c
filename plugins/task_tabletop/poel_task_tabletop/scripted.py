"""The ground-truth scripted controller that proves every goal is reachable.

It sees ground truth (object positions, joint angles) but acts only through
:class:`~poel_task_tabletop.env.TabletopEnv` actions: 4 free-joint deltas and the
gripper, exactly what a learning agent gets. A goal becomes a plan of
waypoints (end-effector points or joint postures, each with a gripper
closure); end-effector waypoints are followed along a straight line by a
carrot that advances a few centimetres per step, turned into joint targets
by the task's inverse kinematics, so the gripper descends vertically onto a
cube instead of sweeping through its neighbours. It uses only the
Simulator protocol through the environment, so every backend can run it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from poel_core.state import SimState

from . import kinematics
from .env import TabletopEnv
from .goals import Goal

OPEN, CLOSED = 0.0, 1.0
CARRY_Z = 0.17  # end-effector height while carrying: the cube clears the 5 cm box walls
APPROACH_Z = 0.13  # height above a cube before descending onto it
GRASP_DZ = 0.015  # end effector this far above the cube centre when closing: fingertips 5 mm above the table
PUSH_Z = 0.045  # end-effector height while pushing: the closed fingertips 1 cm above the table
PUSH_BEHIND = 0.07  # start this far behind the cube centre (pusher face 2 cm behind the cube face)
PUSH_CONTACT = 0.045  # cube centre to end effector while in contact (half cube + half fingertips)
RELEASE_DZ = 0.08  # end effector this far above the box floor when opening


@dataclass
class Waypoint:
    """One leg of a plan: reach ``target`` (ee point (3,) or joints (7,)) with ``gripper`` closure.

    ``tol`` is in metres (ee) or radians (joints); ``speed`` is the carrot's
    advance per step (m); ``hold`` extra steps wait at the waypoint (to let
    the gripper close or open); ``max_steps`` bounds the leg.
    """

    kind: str  # "ee" | "joints"
    target: np.ndarray
    gripper: float
    tol: float = 0.015
    speed: float = 0.04
    hold: int = 0
    max_steps: int = 40
    label: str = ""


@dataclass
class ScriptedController:
    """Follows a plan of waypoints through environment actions."""

    env: TabletopEnv
    plan: list[Waypoint]
    _q: np.ndarray = field(init=False)  # commanded joints (7,), mirrors the env's integration
    _carrot: np.ndarray | None = field(init=False, default=None)
    _leg: int = field(init=False, default=0)
    _steps: int = field(init=False, default=0)
    _held: int = field(init=False, default=0)

    def start(self, state: SimState) -> None:
        self._q = np.array(state.joints, dtype=float)
        self._carrot, self._leg, self._steps, self._held = None, 0, 0, 0

    @property
    def done(self) -> bool:
        return self._leg >= len(self.plan)

    def act(self, state: SimState) -> np.ndarray:
        """The action (5,) for this step, given the current ground truth."""
        robot = self.env.scene.robot
        free = list(robot.free_joints)
        if self.done:
            action = np.zeros(len(free) + 1)
            action[-1] = 2.0 * self._last_gripper() - 1.0
            return action
        wp = self.plan[self._leg]
        goal_q = self._joint_goal(wp)
        delta = np.clip((goal_q[free] - self._q[free]) / robot.max_delta, -1.0, 1.0)
        self._q[free] += delta * robot.max_delta
        self._advance(wp, state)
        return np.concatenate([delta, [2.0 * wp.gripper - 1.0]]).astype(np.float32)

    # ------------------------------------------------------------------ helpers
    def _last_gripper(self) -> float:
        return self.plan[-1].gripper if self.plan else OPEN

    def _joint_goal(self, wp: Waypoint) -> np.ndarray:
        if wp.kind == "joints":
            return np.asarray(wp.target, dtype=float)
        if self._carrot is None:
            self._carrot = kinematics.forward(self._q)[0]
        step = wp.target - self._carrot
        dist = float(np.linalg.norm(step))
        self._carrot = wp.target.copy() if dist <= wp.speed else self._carrot + step / dist * wp.speed
        try:
            return kinematics.inverse(self._carrot, self.env.scene.robot, seed=self._q)
        except ValueError:  # out of reach: stay where the last solution was
            return self._q.copy()

    def _advance(self, wp: Waypoint, state: SimState) -> None:
        self._steps += 1
        if wp.kind == "joints":
            free = list(self.env.scene.robot.free_joints)
            err = float(np.max(np.abs(np.asarray(state.joints)[free] - np.asarray(wp.target)[free])))
        else:
            err = float(np.linalg.norm(state.ee_position - wp.target))
        reached = err <= wp.tol and (wp.kind == "joints" or np.allclose(self._carrot, wp.target))
        if reached:
            self._held += 1
        if (reached and self._held > wp.hold) or self._steps >= wp.max_steps:
            self._leg += 1
            self._steps, self._held = 0, 0
            if wp.kind == "ee":
                self._carrot = wp.target.copy()


# ---------------------------------------------------------------------- plans
def plan_for(goal: Goal, state: SimState, env: TabletopEnv) -> list[Waypoint]:
    """The waypoints that achieve ``goal`` from ``state`` (ground truth)."""
    if goal.category == "posture":
        return [Waypoint("joints", np.array(goal.joints, dtype=float), OPEN, tol=0.05, max_steps=60, label="posture")]
    if goal.category == "reaching":
        above = state.position(goal.object) + np.array([0.0, 0.0, 0.05])
        return [Waypoint("ee", above, OPEN, tol=0.02, label="reach")]
    if goal.category == "pushing":
        return _push_plan(state.position(goal.object), np.array(goal.target_xy, dtype=float))
    if goal.category == "pick_place":
        box = env.scene.box(goal.box)
        plan = _pick_place_plan(state.position(goal.object), np.array(box.position, dtype=float),
                                box.wall_thickness)
        if goal.name.endswith("_home"):
            plan.append(Waypoint("joints", np.array(env.scene.robot.home, dtype=float), OPEN, tol=0.05,
                                 max_steps=30, label="home"))
        return plan
    raise ValueError(f"no plan for goal category {goal.category!r}")


def _pick_place_plan(cube: np.ndarray, box: np.ndarray, floor: float) -> list[Waypoint]:
    grasp = cube + np.array([0.0, 0.0, GRASP_DZ])
    over_cube = np.array([cube[0], cube[1], APPROACH_Z])
    lift = np.array([cube[0], cube[1], CARRY_Z])
    over_box = np.array([box[0], box[1], CARRY_Z])
    release = np.array([box[0], box[1], box[2] + floor + RELEASE_DZ])
    return [
        Waypoint("ee", over_cube, OPEN, tol=0.02, label="above cube"),
        Waypoint("ee", grasp, OPEN, tol=0.008, speed=0.025, hold=1, label="descend"),
        Waypoint("ee", grasp, CLOSED, tol=0.02, hold=5, max_steps=10, label="close"),
        Waypoint("ee", lift, CLOSED, tol=0.02, speed=0.025, label="lift"),
        Waypoint("ee", over_box, CLOSED, tol=0.02, speed=0.035, label="carry"),
        Waypoint("ee", release, CLOSED, tol=0.012, speed=0.025, label="lower"),
        Waypoint("ee", release, OPEN, tol=0.03, hold=4, max_steps=8, label="open"),
        Waypoint("ee", over_box + np.array([0.0, 0.0, 0.03]), OPEN, tol=0.03, label="retreat"),
    ]


def _push_plan(cube: np.ndarray, target_xy: np.ndarray) -> list[Waypoint]:
    d = target_xy - cube[:2]
    d = d / np.linalg.norm(d)  # push direction in the table plane (2,)
    behind = cube[:2] - d * PUSH_BEHIND
    stop = target_xy - d * PUSH_CONTACT
    return [
        Waypoint("ee", np.array([*behind, APPROACH_Z]), CLOSED, tol=0.02, label="behind cube"),
        Waypoint("ee", np.array([*behind, PUSH_Z]), CLOSED, tol=0.01, speed=0.025, label="descend"),
        Waypoint("ee", np.array([*stop, PUSH_Z]), CLOSED, tol=0.015, speed=0.02, max_steps=50, label="push"),
        Waypoint("ee", np.array([*stop, APPROACH_Z]), CLOSED, tol=0.03, label="lift"),
    ]


# ---------------------------------------------------------------------- running
@dataclass(frozen=True)
class Attempt:
    """The outcome of one scripted try at a goal."""

    goal: str
    category: str
    object: str | None
    success: bool
    plan_steps: int  # steps until the plan finished (the episode length if it never did)
    final_state: SimState


def attempt(env: TabletopEnv, goal: Goal, seed: int = 0) -> Attempt:
    """Reset to the standard start, follow the plan, hold until the episode ends, score the final state."""
    _, info = env.reset(seed=seed)
    state = env.sim.get_state()
    controller = ScriptedController(env, plan_for(goal, state, env))
    controller.start(state)
    plan_steps = None
    truncated = False
    t = 0
    while not truncated:
        _, _, _, truncated, info = env.step(controller.act(state))
        t += 1
        state = SimState.from_dict(info["state"])
        if plan_steps is None and controller.done:
            plan_steps = t
    return Attempt(goal.name, goal.category, goal.object, goal.success(state, env.scene),
                   plan_steps if plan_steps is not None else t, state)
