"""Lifting a 2D box to a 3D world position.

With a depth image, the box centre's ray is followed to the object's visible
surface and then on by the distance from that surface to the centre of a
cube of the object's size. The surface depth is a low percentile of the
depths of the box's inner pixels that have the object's colour (so the table
behind a small cube, or gripper fingers in front of a held one, do not count);
the inner part grows until enough such pixels are found, and falls back to
every inner pixel when colour finds none. With no depth, the ray is cut with
the horizontal plane through the centre of an object resting on the table.
Trays are static and stand on the table, so their position is the floor
centre under the ray's cut with the plane at half wall height.

Measured on 150 held-out scenes per simulator at 160 x 160 with the true
boxes (``poel detector eval`` reports it as ``lifting_error_true_boxes``):
cube error median 0.5 cm, 95th percentile 1.4 cm (PyBullet) and 1.9 cm
(MuJoCo), against 0.5 / 1.9 and 0.5 / 2.7 cm without the colour test.
"""

from __future__ import annotations

import numpy as np
from poel_task_tabletop.scene import DEFAULT_SCENE, Scene

from poel_core.records import CameraParams

#: Boxes put pixel j on [j, j + 1) (centre j + 0.5); cameras centre pixel j at coordinate j (the
#: conformance kit compares mask centroids in pixel indices with ``CameraParams.project``).
PIXEL_OFFSET = 0.5
#: Fractions of the box (per side) searched in turn for pixels of the object's colour.
INNER = (0.3, 0.6, 1.0)
#: Percentile of those depths taken as the visible surface.
SURFACE_PERCENTILE = 30.0
#: Largest distance between a pixel's chromaticity (r, g, b) / (r + g + b) and the object's.
CHROMA_TOLERANCE = 0.1


def camera_centre(camera: CameraParams) -> np.ndarray:
    """World position (3,) of the camera's optical centre."""
    R, t = camera.world_to_camera[:3, :3], camera.world_to_camera[:3, 3]
    return -R.T @ t


def pixel_ray(camera: CameraParams, u: float, v: float) -> np.ndarray:
    """Unit world direction (3,) of the ray through pixel coordinates (u, v)."""
    d = camera.unproject(u, v, 1.0) - camera_centre(camera)
    return d / np.linalg.norm(d)


def ray_plane(camera: CameraParams, u: float, v: float, z: float) -> np.ndarray | None:
    """World point (3,) where the ray through (u, v) meets the plane at height ``z``, or None."""
    origin, ray = camera_centre(camera), pixel_ray(camera, u, v)
    if abs(ray[2]) < 1e-6:
        return None
    s = (z - origin[2]) / ray[2]
    return origin + s * ray if s > 0 else None


def inner_region(box: tuple[float, float, float, float], inner: float, shape: tuple[int, ...]) -> tuple[slice, slice]:
    """Row and column slices of the central ``inner`` fraction of ``box`` (at least one pixel)."""
    h, w = shape[:2]
    x0, y0, x1, y1 = box
    cx, cy, hw, hh = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) * inner / 2, (y1 - y0) * inner / 2
    c0, c1 = int(np.clip(np.floor(cx - hw), 0, w - 1)), int(np.clip(np.ceil(cx + hw), 1, w))
    r0, r1 = int(np.clip(np.floor(cy - hh), 0, h - 1)), int(np.clip(np.ceil(cy + hh), 1, h))
    return slice(r0, max(r1, r0 + 1)), slice(c0, max(c1, c0 + 1))


def surface_depth(
    depth: np.ndarray,
    box: tuple[float, float, float, float],
    rgb: np.ndarray | None = None,
    colour: tuple[float, float, float] | None = None,
) -> float | None:
    """Camera-frame depth (m) of the object's visible surface inside ``box`` (pixels of ``depth``)."""
    if rgb is not None and colour is not None:
        ref = np.asarray(colour, dtype=float)
        ref = ref / max(ref.sum(), 1e-6)
        for inner in INNER:
            rows, cols = inner_region(box, inner, depth.shape)
            patch = rgb[rows, cols].astype(np.float64)  # (h, w, 3)
            chroma = patch / (patch.sum(axis=-1, keepdims=True) + 1e-6)
            d = depth[rows, cols]
            ok = (np.linalg.norm(chroma - ref, axis=-1) < CHROMA_TOLERANCE) & np.isfinite(d) & (d > 0)
            if ok.sum() >= 2:
                return float(np.percentile(d[ok], SURFACE_PERCENTILE))
    rows, cols = inner_region(box, INNER[0], depth.shape)
    d = depth[rows, cols]
    d = d[np.isfinite(d) & (d > 0)]
    return float(np.percentile(d, SURFACE_PERCENTILE)) if d.size else None


def centre_offset(ray: np.ndarray, size: float) -> float:
    """Distance along ``ray`` from a cube's visible surface to its centre.

    A ray through the centre of an axis-aligned cube of edge ``size`` leaves
    it after (size / 2) / max|ray component|; the yaw is unknown, so the
    horizontal part is taken at 45 degrees, the middle of its range.
    """
    horizontal = np.hypot(ray[0], ray[1]) / np.sqrt(2.0)
    return 0.5 * size / max(abs(ray[2]), horizontal, 1e-3)


def lift(
    label: str,
    box: tuple[float, float, float, float],
    camera: CameraParams,
    depth: np.ndarray | None = None,
    scene: Scene = DEFAULT_SCENE,
    rgb: np.ndarray | None = None,
) -> tuple[float, float, float] | None:
    """World position of object ``label`` seen in ``box``.

    ``box`` is in pixels of the ``camera``'s image; ``depth`` (H, W) and
    ``rgb`` (H, W, 3), when given, are that image's depth and colours.
    """
    u, v = (box[0] + box[2]) / 2 - PIXEL_OFFSET, (box[1] + box[3]) / 2 - PIXEL_OFFSET
    boxes = {b.name: b for b in scene.boxes}
    if label in boxes:  # trays stand on the table: floor centre under the ray's cut at half height
        spec = boxes[label]
        p = ray_plane(camera, u, v, scene.table_height + spec.wall_height / 2)
        return None if p is None else (float(p[0]), float(p[1]), float(scene.table_height))
    cube = next((c for c in scene.cubes if c.name == label), None)
    size = cube.size if cube is not None else 0.05
    if depth is not None:
        d = surface_depth(depth, box, rgb, cube.rgba[:3] if cube is not None else None)
        if d is not None:
            ray = pixel_ray(camera, u, v)
            p = camera.unproject(u, v, d) + centre_offset(ray, size) * ray
            return float(p[0]), float(p[1]), float(p[2])
    p = ray_plane(camera, u, v, scene.table_height + size / 2)
    return None if p is None else (float(p[0]), float(p[1]), float(p[2]))
