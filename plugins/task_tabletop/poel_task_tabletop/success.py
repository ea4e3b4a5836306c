"""Success tests of the four goal categories, and the two purpose labels.

All are pure functions of ground-truth :class:`SimState` and read their
thresholds from :mod:`poel_task_tabletop.thresholds`; "within r" means distance <= r.
"""

from __future__ import annotations

import numpy as np

from poel_core.state import SimState

from . import thresholds as T
from .scene import DEFAULT_SCENE, BoxSpec, Scene

#: Slack for floating-point round-off, so a value exactly at a threshold counts as "within".
_EPS = 1e-9


def posture_error(state: SimState, target_joints: np.ndarray, scene: Scene = DEFAULT_SCENE) -> float:
    """The largest free-joint error from the target (rad)."""
    free = list(scene.robot.free_joints)
    return float(np.max(np.abs(np.asarray(state.joints)[free] - np.asarray(target_joints)[free])))


def posture_success(state: SimState, target_joints: np.ndarray, scene: Scene = DEFAULT_SCENE) -> bool:
    """Every free joint within ``POSTURE_TOLERANCE`` rad of the target."""
    return posture_error(state, target_joints, scene) <= T.POSTURE_TOLERANCE + _EPS


def reach_success(state: SimState, cube: str) -> bool:
    """End effector within ``REACH_RADIUS`` of the cube centre."""
    return bool(np.linalg.norm(state.ee_position - state.position(cube)) <= T.REACH_RADIUS + _EPS)


def push_success(state: SimState, cube: str, target_xy: np.ndarray) -> bool:
    """Cube centre within ``PUSH_RADIUS`` of the target, in the table plane."""
    return bool(np.linalg.norm(state.position(cube)[:2] - np.asarray(target_xy)[:2]) <= T.PUSH_RADIUS + _EPS)


def inside_box(position: np.ndarray, box: BoxSpec) -> bool:
    """A point inside the box's inner footprint, at most ``BOX_INSIDE_MAX_HEIGHT`` above its floor."""
    half = np.asarray(box.inner) / 2 - T.BOX_INSIDE_MARGIN
    d = np.abs(np.asarray(position)[:2] - np.asarray(box.position)[:2])
    height = position[2] - box.position[2]
    return bool(np.all(d <= half + _EPS) and -_EPS <= height <= T.BOX_INSIDE_MAX_HEIGHT + _EPS)


def place_success(state: SimState, cube: str, box: str, scene: Scene = DEFAULT_SCENE) -> bool:
    """Cube inside the named box."""
    return inside_box(state.position(cube), scene.box(box))


def proximity_label(state: SimState, obj: str) -> bool:
    """Purpose label: end effector within ``PROXIMITY_RADIUS`` of the object."""
    return bool(np.linalg.norm(state.ee_position - state.position(obj)) <= T.PROXIMITY_RADIUS + _EPS)


def lifting_label(state: SimState, obj: str, initial_height: float) -> bool:
    """Purpose label: object at least ``LIFT_HEIGHT`` above its initial height."""
    return bool(state.position(obj)[2] - initial_height >= T.LIFT_HEIGHT - _EPS)


def labels(state: SimState, initial_heights: dict[str, float]) -> dict[str, dict[str, bool]]:
    """Both labels for every object with a known initial height."""
    return {
        name: {"proximity": proximity_label(state, name), "lifting": lifting_label(state, name, z0)}
        for name, z0 in initial_heights.items()
    }
