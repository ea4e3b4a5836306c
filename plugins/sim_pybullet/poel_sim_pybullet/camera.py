"""The scene camera as PyBullet matrices and as OpenCV-convention :class:`CameraParams`.

PyBullet renders with OpenGL matrices (camera looks along -z, y up, column
major); detectors and the conformance kit use OpenCV intrinsics and a
world-to-camera transform (z forward, y down). Both are derived here from
the same :class:`CameraSpec`, so pixels and projections agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from poel_task_tabletop.scene import CameraSpec

from poel_core.records import CameraParams

from ._pybullet import p

_GL_TO_CV = np.diag([1.0, -1.0, -1.0, 1.0])  # flip y and z: OpenGL eye frame -> OpenCV camera frame


@dataclass(frozen=True)
class CameraMatrices:
    """What one resolution needs: PyBullet's view/projection lists and the OpenCV parameters."""

    view: tuple[float, ...]  # 16, column major
    projection: tuple[float, ...]  # 16, column major
    params: CameraParams
    near: float
    far: float

    def depth_metres(self, zbuffer: np.ndarray) -> np.ndarray:
        """OpenGL depth buffer in [0, 1] (H, W) -> distance along the camera z axis (H, W) in metres."""
        n, f = self.near, self.far
        return (f * n / (f - (f - n) * zbuffer)).astype(np.float32)


def camera_matrices(spec: CameraSpec, width: int, height: int) -> CameraMatrices:
    """Matrices for the scene camera rendered at ``width`` x ``height`` pixels."""
    view = p.computeViewMatrix(spec.eye, spec.target, spec.up)
    projection = p.computeProjectionMatrixFOV(spec.fovy_deg, width / height, spec.near, spec.far)
    gl_view = np.array(view, dtype=np.float64).reshape(4, 4).T  # column major -> row major
    world_to_camera = _GL_TO_CV @ gl_view
    f = (height / 2.0) / math.tan(math.radians(spec.fovy_deg) / 2.0)
    # Principal point in pixel-index coordinates (what a mask's centroid gives). An exact viewport
    # would put it at (W/2 - 0.5, H/2 - 0.5); PyBullet's tiny renderer samples half a pixel off in
    # both axes (measured with small spheres at several resolutions: +0.5 px in x, -0.5 px in y).
    K = np.array([[f, 0.0, width / 2.0], [0.0, f, height / 2.0 - 1.0], [0.0, 0.0, 1.0]])
    return CameraMatrices(view, projection, CameraParams(width, height, K, world_to_camera), spec.near, spec.far)
