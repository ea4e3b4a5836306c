"""The render-only low-polygon arm: same physics, nearly the same pixels, fewer triangles."""

from __future__ import annotations

import re

import numpy as np
import pytest
from poel_sim_pybullet import lowpoly
from poel_sim_pybullet.sim import PyBulletSim

from poel_core.errors import ConfigError


@pytest.fixture(scope="module")
def pair():
    sims = PyBulletSim(visual="full"), PyBulletSim(visual="lowpoly")
    yield sims
    for s in sims:
        s.close()


def test_cluster_reduces_and_keeps_extent():
    import pybullet_data

    path = f"{pybullet_data.getDataPath()}/kuka_iiwa/meshes/link_1.obj"
    verts, faces = lowpoly.read_obj(lowpoly.Path(path))
    v2, f2 = lowpoly.cluster(verts, faces, lowpoly.DEFAULT_CELL)
    assert len(f2) < 0.6 * len(faces)
    assert np.all(np.abs(v2.min(0) - verts.min(0)) < lowpoly.DEFAULT_CELL)
    assert np.all(np.abs(v2.max(0) - verts.max(0)) < lowpoly.DEFAULT_CELL)


def test_only_visual_meshes_change(tmp_path, monkeypatch):
    monkeypatch.setenv("POEL_CACHE", str(tmp_path))
    sdf = lowpoly.lowpoly_robot_sdf()
    assert sdf.is_relative_to(tmp_path) and sdf.exists()
    uris = re.findall(r"<uri>([^<]+)</uri>", sdf.read_text())
    obj = [u for u in uris if u.endswith(".obj")]
    assert len(obj) == 8 and all(u.startswith(str(tmp_path)) for u in obj)
    assert all("pybullet_data" in u for u in uris if not u.endswith(".obj"))  # collisions: the originals
    assert lowpoly.lowpoly_robot_sdf() == sdf  # built once, then reused


def test_same_physics_nearly_same_pixels(pair):
    full, low = pair
    rng = np.random.default_rng(0)
    for s in pair:
        s.reset()
    target = np.array(full.scene.robot.home, dtype=float)
    for _ in range(20):
        target[[0, 1, 3, 5]] += rng.uniform(-0.05, 0.05, 4)
        for s in pair:
            s.control(target, 0.0)
            s.step(24)
    a, b = full.get_state(), low.get_state()
    assert np.array_equal(a.joints, b.joints)
    diff = np.abs(full.render().rgb.astype(int) - low.render().rgb.astype(int)).sum(-1)
    assert (diff > 30).mean() < 0.01


def test_unknown_visual():
    with pytest.raises(ConfigError, match="unknown visual"):
        PyBulletSim(visual="wireframe")
