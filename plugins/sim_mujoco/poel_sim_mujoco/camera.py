"""The scene camera as a look-at frame, in MuJoCo's and OpenCV's conventions.

MuJoCo cameras look along their local -z with y up; :class:`CameraParams`
uses OpenCV's x right, y down, z forward. Both come from the same right and
up vectors here, so the intrinsics and extrinsics match what MuJoCo draws.
Pixel centres sit at integer coordinates (pixel (0, 0) is centred at
(0, 0)), so the principal point of a W x H image is ((W - 1) / 2, (H - 1) / 2).
"""

from __future__ import annotations

import math

import numpy as np
from poel_task_tabletop.scene import CameraSpec

from poel_core.records import CameraParams


def look_at_axes(spec: CameraSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit vectors (3,) right, up and forward of the camera in world coordinates."""
    eye, target, up = (np.asarray(v, dtype=float) for v in (spec.eye, spec.target, spec.up))
    forward = target - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    if np.linalg.norm(right) < 1e-9:
        raise ValueError("camera 'up' is parallel to the viewing direction")
    right /= np.linalg.norm(right)
    return right, np.cross(right, forward), forward


def intrinsics(fovy_deg: float, width: int, height: int) -> np.ndarray:
    """Pinhole K (3, 3) for a vertical field of view; square pixels as MuJoCo renders them."""
    f = (height / 2.0) / math.tan(math.radians(fovy_deg) / 2.0)
    return np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])


def camera_params(spec: CameraSpec, width: int | None = None, height: int | None = None) -> CameraParams:
    """Intrinsics and world_to_camera (4, 4), OpenCV convention, at ``width`` x ``height``."""
    width, height = width or spec.width, height or spec.height
    right, up, forward = look_at_axes(spec)
    R = np.stack([right, -up, forward])  # rows: camera x (right), y (down), z (forward) in world
    world_to_camera = np.eye(4)
    world_to_camera[:3, :3] = R
    world_to_camera[:3, 3] = -R @ np.asarray(spec.eye, dtype=float)
    return CameraParams(width, height, intrinsics(spec.fovy_deg, width, height), world_to_camera)
