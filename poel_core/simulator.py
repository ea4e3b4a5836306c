"""What a simulator backend must offer (a structural protocol), and the conventions it must meet.

Goals, success tests and labels are computed from :class:`SimState`, so they mean the same on every backend
only if every backend meets these (the kit checks them; the cross-backend checks compare with PyBullet).
Capabilities announce the optional parts: ``depth``, ``segmentation``, ``set_state``.

Scene
    ``factory(scene=SCENE, **options)`` builds exactly that scene (the
    task's, ``get_task(name).scene``; the tabletop's is
    :class:`poel_task_tabletop.scene.Scene`), exposed as ``self.scene``: passed,
    never looked up. Every object of ``scene.objects`` exists under its ``name``.
Units and frames
    Metres, radians, seconds. World frame: z up, the table top at z = 0, the
    robot base at the origin facing +x. ``step(n)`` advances ``n`` substeps of
    ``1 / scene.physics_hz`` s; one agent step is ``scene.substeps`` of them.
Quaternions
    ``(x, y, z, w)``, scalar last (PyBullet's order; MuJoCo stores
    ``(w, x, y, z)``: convert). After ``reset`` a cube's quaternion is its
    yaw ``CubeSpec.yaw`` about z, ``(0, 0, sin(yaw/2), cos(yaw/2))``.
Robot
    The Kuka LBR iiwa 7 joint chain of :mod:`poel_task_tabletop.kinematics`
    (``JOINT_ORIGINS``, from ``kuka_iiwa/model.urdf``): joint ``i`` turns
    about the local z axis of its origin frame, angles ``(7,)`` in rad within
    ``scene.robot.joint_limits``, zero where the URDF has zero, so that
    ``kinematics.forward(state.joints)[0]`` is ``state.ee_position`` (within
    about 1 cm; the cross-backend check). ``ee_position`` is the point between
    the fingertips: ``EE_OFFSET`` along the tool axis (local z of the joint-7
    frame) and ``EE_LATERAL`` along its local y. ``reset`` puts the joints
    at ``scene.robot.home``. The gripper is one closure in [0, 1], 0 open.
Rendering
    The fixed camera of ``scene.camera`` (default size ``width`` x
    ``height``). ``Frame.rgb`` (H, W, 3) uint8; ``Frame.depth`` (H, W) float32
    metres along the camera's z axis (not a normalised depth buffer);
    ``Frame.segmentation`` (H, W) int32: id ``i`` for ``scene.objects[i]``
    (cubes, then boxes), -1 for background, table and robot, and
    ``Frame.seg_ids == dict(enumerate(o.name for o in scene.objects))``.
    ``Frame.camera`` is a :class:`~poel_core.records.CameraParams` (OpenCV: x
    right, y down, z forward) whose projection of an object's centre falls
    on its mask.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from .records import CameraParams, Frame
from .state import SimState


@runtime_checkable
class Simulator(Protocol):
    """A headless physics scene built from a task's scene (see the conventions above)."""

    scene: Any  # the task's scene: cubes, boxes, robot, camera, physics_hz, substeps, objects

    def reset(self, seed: int | None = None) -> SimState:
        """Put the robot at ``scene.robot.home`` (gripper open) and every object at its scene pose, at rest."""

    def get_state(self) -> SimState:
        """Ground truth: joints (7,) rad, gripper closure, ``ee_position`` (3,) m, object poses (m, x-y-z-w)."""

    def set_state(self, state: SimState) -> None:
        """Teleport robot joints, gripper and objects to ``state`` (velocities zeroed)."""

    def set_object_pose(self, name: str, position: Sequence[float], quat: Sequence[float]) -> None:
        """Teleport one object (used to put a fallen cube back)."""

    def control(self, joint_targets: np.ndarray, gripper: float) -> None:
        """Hold position targets for the 7 joints (rad) and the gripper closure; a 0.3 rad step is reached in 1 s."""

    def step(self, n: int = 1) -> None:
        """Advance the physics ``n`` substeps."""

    def render(
        self, width: int | None = None, height: int | None = None, depth: bool = False, segmentation: bool = False
    ) -> Frame:
        """Render the fixed scene camera (default size: ``scene.camera``); see Rendering above."""

    def camera(self, width: int | None = None, height: int | None = None) -> CameraParams:
        """Intrinsics and extrinsics of the scene camera at that resolution."""

    def close(self) -> None: ...
