"""A tiny numpy ray caster of axis-aligned boxes on the table, for geometry tests without a simulator.

It follows the conventions the simulators follow (OpenCV camera, pixel j
centred at coordinate j, depth along the camera z axis), so the lifting code
can be checked against exact ground truth.
"""

from __future__ import annotations

import math

import numpy as np
from poel_task_tabletop.scene import DEFAULT_SCENE, CameraSpec

from poel_core.records import CameraParams, Frame


def camera(spec: CameraSpec = DEFAULT_SCENE.camera, size: int = 160) -> CameraParams:
    eye, target, up = (np.asarray(v, dtype=float) for v in (spec.eye, spec.target, spec.up))
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    down = -np.cross(right, forward)
    R = np.stack([right, down, forward])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, -R @ eye
    f = (size / 2) / math.tan(math.radians(spec.fovy_deg) / 2)
    K = np.array([[f, 0, (size - 1) / 2], [0, f, (size - 1) / 2], [0, 0, 1.0]])
    return CameraParams(size, size, K, T)


def render(cam: CameraParams, boxes: list[tuple[str, np.ndarray, np.ndarray, tuple[int, int, int]]]) -> Frame:
    """Boxes are (name, centre (3,), half extents (3,), rgb); the table is the plane z = 0."""
    h, w = cam.height, cam.width
    vv, uu = np.mgrid[0:h, 0:w].astype(float)
    dirs_cam = np.stack([(uu - cam.K[0, 2]) / cam.K[0, 0], (vv - cam.K[1, 2]) / cam.K[1, 1], np.ones_like(uu)], -1)
    R, t = cam.world_to_camera[:3, :3], cam.world_to_camera[:3, 3]
    origin = -R.T @ t
    dirs = dirs_cam @ R  # (H, W, 3) world directions with camera-z component 1
    best = np.full((h, w), np.inf)  # ray parameter = camera-frame depth (z component is 1)
    rgb = np.full((h, w, 3), 200, np.uint8)
    seg = -np.ones((h, w), np.int32)
    s_table = (0.0 - origin[2]) / dirs[..., 2]
    table = s_table > 0
    best[table] = s_table[table]
    rgb[table] = (170, 140, 110)
    ids = {}
    for k, (name, centre, half, colour) in enumerate(boxes):
        with np.errstate(divide="ignore", invalid="ignore"):
            lo = (centre - half - origin) / dirs
            hi = (centre + half - origin) / dirs
        near = np.max(np.minimum(lo, hi), axis=-1)
        far = np.min(np.maximum(lo, hi), axis=-1)
        hit = (near <= far) & (near > 0) & (near < best)
        best[hit] = near[hit]
        rgb[hit] = colour
        seg[hit] = k
        ids[k] = name
    return Frame(rgb, cam, best.astype(np.float32), seg, ids)
