"""The conventions poel_core.simulator states, held against every installed simulator (fast checks only)."""

from __future__ import annotations

import numpy as np
import pytest
from poel_task_tabletop import kinematics
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.registry import get_registry


@pytest.fixture(scope="module", params=get_registry().names("simulator"))
def sim(request):
    sim = get_registry().create("simulator", request.param, scene=DEFAULT_SCENE)  # the scene is passed
    yield sim
    sim.close()


def test_segmentation_ids_follow_scene_objects(sim):
    frame = sim.render(segmentation=True)
    assert dict(frame.seg_ids) == dict(enumerate(o.name for o in sim.scene.objects))
    assert frame.segmentation.dtype == np.int32 and frame.segmentation.min() == -1  # background, table, robot
    assert set(np.unique(frame.segmentation)) <= {-1, *range(len(sim.scene.objects))}


def test_quaternions_are_xyzw_and_joints_follow_the_core_chain(sim):
    state = sim.reset(seed=0)
    for cube in sim.scene.cubes:
        q = state.objects[cube.name].quat
        assert abs(abs(q @ [0, 0, np.sin(cube.yaw / 2), np.cos(cube.yaw / 2)]) - 1) < 1e-6, (cube.name, q)
    assert np.linalg.norm(kinematics.forward(state.joints)[0] - state.ee_position) <= 0.01


def test_depth_is_metres_along_the_camera_axis(sim):
    frame = sim.render(depth=True, segmentation=True)
    cube = sim.scene.cubes[0]
    ys, xs = np.nonzero(frame.mask(cube.name))
    # the visible top of a cube is nearer the camera than its centre, by less than its size
    centre_depth = frame.camera.project(np.array([cube.position]))[0, 2]
    seen = float(np.median(frame.depth[ys, xs]))
    assert centre_depth - cube.size < seen < centre_depth, (seen, centre_depth)
