"""A render-only low-polygon copy of the iiwa model, for fast 64x64 frames.

The iiwa's visual meshes have about 15,000 triangles; at 64x64 pixels a
triangle covers a hundredth of a pixel, yet PyBullet's tiny renderer pays
for each one, and the arm made four fifths of a frame's cost. Vertex
clustering on a grid of ``cell`` metres keeps the silhouette within about
a pixel at the camera's distance, cuts the arm from 14,758 to 4,707
triangles and halves the frame time. Only visual meshes change: collision
shapes, masses and joints are the original SDF's, so the physics is the
same. The copy is written once to a cache directory and reused.
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
from pathlib import Path

import numpy as np
import pybullet_data

from .build import ROBOT_SDF

# m: 1.4 px at the camera's ~1 m distance in a 64x64 frame. Measured on the home scene: 4.3 -> 2.2 ms a
# frame, 14 of 4096 pixels differ visibly from the full meshes (mean difference 0.2 of 255).
DEFAULT_CELL = 0.02


def cache_root() -> Path:
    """``$POEL_CACHE`` or ``$XDG_CACHE_HOME/poel`` (``~/.cache/poel``)."""
    if os.environ.get("POEL_CACHE"):
        return Path(os.environ["POEL_CACHE"])
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "poel"


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangles (F, 3) of a Wavefront OBJ (polygons are fanned)."""
    verts, faces = [], []
    for line in path.read_text().splitlines():
        if line.startswith("v "):
            verts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            idx = [int(tok.split("/")[0]) - 1 for tok in line.split()[1:]]
            faces.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
    return np.array(verts, dtype=np.float64), np.array(faces, dtype=np.int64)


def cluster(verts: np.ndarray, faces: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertex clustering: merge vertices per grid cell (mean position), drop collapsed and repeated faces."""
    keys = np.floor(verts / cell).astype(np.int64)  # (V, 3)
    _, label, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    label = label.reshape(-1)
    merged = np.zeros((len(counts), 3))
    np.add.at(merged, label, verts)
    merged /= counts[:, None]
    tri = label[faces]  # (F, 3)
    keep = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
    tri = tri[keep]
    _, first = np.unique(np.sort(tri, axis=1), axis=0, return_index=True)
    return merged, tri[np.sort(first)]


def vertex_normals(verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (V, 3), for smooth shading like the original meshes."""
    n = np.cross(verts[faces[:, 1]] - verts[faces[:, 0]], verts[faces[:, 2]] - verts[faces[:, 0]])  # (F, 3)
    out = np.zeros_like(verts)
    for k in range(3):
        np.add.at(out, faces[:, k], n)
    return out / np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-12)


def write_obj(path: Path, verts: np.ndarray, faces: np.ndarray) -> None:
    normals = vertex_normals(verts, faces)
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts]
    lines += [f"vn {x:.5f} {y:.5f} {z:.5f}" for x, y, z in normals]
    lines += [f"f {a + 1}//{a + 1} {b + 1}//{b + 1} {c + 1}//{c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")


def lowpoly_robot_sdf(cell: float = DEFAULT_CELL) -> Path:
    """Path of the robot SDF whose visual OBJ meshes are clustered at ``cell`` metres (built once)."""
    source = Path(pybullet_data.getDataPath()) / ROBOT_SDF
    text = source.read_text()
    tag = hashlib.sha1(f"{cell}:{source.stat().st_size}:{source.stat().st_mtime_ns}".encode()).hexdigest()[:12]
    target = cache_root() / "sim_pybullet" / f"iiwa-lowpoly-{tag}"
    sdf = target / source.name
    if sdf.exists():
        return sdf
    target.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(dir=target.parent, prefix=".build-"))
    meshes = source.parent / "meshes"

    def uri(match: re.Match) -> str:
        rel = match.group(1).lstrip("/")
        if rel.endswith(".obj"):  # every .obj in this SDF is a visual mesh
            verts, faces = cluster(*read_obj(source.parent / rel), cell)
            write_obj(work / Path(rel).name, verts, faces)
            return f"<uri>{target / Path(rel).name}</uri>"  # where the files live after the rename
        return f"<uri>{meshes / Path(rel).name}</uri>"

    (work / source.name).write_text(re.sub(r"<uri>\s*([^<]+?)\s*</uri>", uri, text))
    try:
        work.rename(target)  # atomic: a concurrent builder's copy wins, ours is dropped
    except OSError:
        for f in work.iterdir():
            f.unlink()
        work.rmdir()
    return sdf
