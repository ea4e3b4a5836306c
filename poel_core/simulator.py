"""What a simulator backend must offer (a structural protocol).

A simulator builds :data:`poel_core.scene.DEFAULT_SCENE` and exposes ground
truth as :class:`SimState`. The Gymnasium environment, goal rendering, the
scripted controller and the cross-backend tests use only this interface, so
a new physics engine needs nothing else to join.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from .records import CameraParams, Frame
from .scene import Scene
from .state import SimState


@runtime_checkable
class Simulator(Protocol):
    """A headless physics scene of the POEL tabletop.

    Capabilities (strings in the backend record) announce optional parts:
    ``"depth"``, ``"segmentation"``, ``"set_state"``.
    """

    scene: Scene

    def reset(self, seed: int | None = None) -> SimState:
        """Put the robot at home and every object at its scene position."""
        ...

    def get_state(self) -> SimState:
        """Ground truth: joint angles, gripper opening, object poses, end effector."""
        ...

    def set_state(self, state: SimState) -> None:
        """Teleport robot joints, gripper and objects to ``state`` (velocities zeroed)."""
        ...

    def set_object_pose(self, name: str, position: Sequence[float], quat: Sequence[float]) -> None:
        """Teleport one object (used to put a fallen cube back)."""
        ...

    def control(self, joint_targets: np.ndarray, gripper: float) -> None:
        """Set position targets for the 7 joints (rad) and the gripper closure in [0, 1]."""
        ...

    def step(self, n: int = 1) -> None:
        """Advance the physics ``n`` substeps."""
        ...

    def render(
        self, width: int | None = None, height: int | None = None, depth: bool = False, segmentation: bool = False
    ) -> Frame:
        """Render the fixed scene camera."""
        ...

    def camera(self, width: int | None = None, height: int | None = None) -> CameraParams:
        """Intrinsics and extrinsics of the scene camera at that resolution."""
        ...

    def close(self) -> None: ...
