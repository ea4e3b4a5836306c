"""The conformance kit on the PyBullet backend, plus camera/depth checks the kit does not make."""

from __future__ import annotations

import numpy as np
import pytest
from poel_sim_pybullet.plugin import CAPABILITIES
from poel_task_tabletop.testing import SimulatorConformance

from poel_core.registry import create, get_registry


@pytest.fixture(scope="module")
def simulator():
    sim = create("simulator", "pybullet")
    yield sim
    sim.close()


class TestPyBulletConformance(SimulatorConformance):
    capabilities = CAPABILITIES


def test_registered_with_capabilities():
    backend = get_registry().get("simulator", "pybullet")
    assert backend.capabilities == frozenset({"depth", "segmentation", "set_state"})


def test_depth_unprojects_onto_the_table(simulator):
    """Depth is metres along the camera z axis: table pixels lift back to z = 0, cube tops to 5 cm."""
    simulator.reset()
    frame = simulator.render(depth=True, segmentation=True)
    cam = frame.camera
    table = (frame.segmentation == -1) & (frame.depth < 2.0)
    table[:52] = False  # rows 52-61 see only the table top (cubes and robot are higher up,
    table[62:] = False  # the last two rows see the front face of the table slab)
    rows, cols = np.nonzero(table)
    heights = [cam.unproject(u, v, frame.depth[v, u])[2] for v, u in zip(rows[::7], cols[::7], strict=True)]
    assert len(heights) > 20
    assert np.max(np.abs(heights)) < 0.01
    ys, xs = np.nonzero(frame.mask("red_cube"))
    top = [cam.unproject(u, v, frame.depth[v, u])[2] for v, u in zip(ys, xs, strict=True)]
    assert 0.0 < np.median(top) <= 0.055  # the visible faces of a 5 cm cube


def test_render_other_resolution(simulator):
    simulator.reset()
    frame = simulator.render(128, 96, segmentation=True)
    assert frame.rgb.shape == (96, 128, 3)
    assert frame.camera.width == 128 and frame.camera.height == 96
    for cube in simulator.scene.cubes:
        uv = frame.camera.project(np.array([cube.position]))[0]
        ys, xs = np.nonzero(frame.mask(cube.name))
        assert abs(xs.mean() - uv[0]) < 3 and abs(ys.mean() - uv[1]) < 3


def test_boxes_are_segmented(simulator):
    simulator.reset()
    frame = simulator.render(segmentation=True)
    for box in simulator.scene.boxes:
        assert frame.mask(box.name).sum() > 10


def test_cubes_rest_without_drifting(simulator):
    state = simulator.reset()
    simulator.step(simulator.scene.substeps * 50)  # 5 simulated seconds
    after = simulator.get_state()
    for cube in simulator.scene.cubes:
        assert np.linalg.norm(after.position(cube.name) - state.position(cube.name)) < 1e-3


def test_two_simulators_are_independent():
    a, b = create("simulator", "pybullet"), create("simulator", "pybullet")
    try:
        a.reset(), b.reset()
        target = np.array(a.scene.robot.home) + np.array([0.5, 0, 0, 0, 0, 0, 0])
        a.control(target, 0.0)
        a.step(120)
        assert abs(a.get_state().joints[0] - 0.5) < 0.1
        assert abs(b.get_state().joints[0]) < 1e-6
    finally:
        a.close(), b.close()
