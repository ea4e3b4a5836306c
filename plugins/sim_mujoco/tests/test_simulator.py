"""The MuJoCo simulator: the conformance kit, tracking, a real grasp and lift, and rendering."""

from __future__ import annotations

import numpy as np
import pytest
from poel_sim_mujoco import MujocoSimulator
from poel_task_tabletop import kinematics
from poel_task_tabletop.testing import SimulatorConformance

from poel_core.errors import ConfigError
from poel_core.testing.checks import check_control_moves_arm


@pytest.fixture(scope="module")
def shared():
    sim = MujocoSimulator()
    yield sim
    sim.close()


@pytest.fixture
def simulator(shared):
    shared.reset(seed=0)
    return shared


class TestMujocoConformance(SimulatorConformance):
    capabilities = {"depth", "segmentation", "set_state"}


def test_joints_track_targets_within_two_hundredths(simulator):
    home = np.array(simulator.scene.robot.home)
    for delta in ([0.4, 0.2, 0, -0.3, 0, 0.3, 0], [-0.8, -0.3, 0.5, 0.4, -0.5, -0.4, 0.8]):
        target = home + np.array(delta)
        simulator.control(target, 0.0)
        simulator.step(simulator.scene.substeps * 10)
        err = np.abs(simulator.get_state().joints - target).max()
        assert err < 0.02, f"joint error {err:.4f} rad after 1 s"


def test_joints_follow_a_moving_target_at_the_agent_rate(simulator):
    """The environment moves targets by up to max_delta per step; the lag must stay small."""
    target = np.array(simulator.scene.robot.home)
    worst = 0.0
    for _ in range(8):
        target[[0, 1, 3]] += simulator.scene.robot.max_delta * np.array([1.0, -0.5, 0.5])
        simulator.control(target, 0.0)
        simulator.step(simulator.scene.substeps)
        worst = max(worst, np.abs(simulator.get_state().joints - target).max())
    assert worst < 0.05, f"joints lag {worst:.3f} rad behind a 1 rad/s target"


def _move(sim, point, closure, seconds=1.0):
    sim.control(kinematics.inverse(np.asarray(point, dtype=float), sim.scene.robot), closure)
    sim.step(int(seconds * sim.scene.physics_hz))
    return sim.get_state()


def test_gripper_grasps_and_lifts_a_cube_into_a_box(simulator):
    cube = simulator.scene.cube("blue_cube")
    box = simulator.scene.box("right_box")
    c = np.array(cube.position)
    _move(simulator, c + [0, 0, 0.15], 0.0)
    state = _move(simulator, c, 0.0)
    assert np.linalg.norm(state.ee_position - c) < 0.01
    state = _move(simulator, c, 1.0)
    assert 0.3 < state.gripper < 0.7, f"closure {state.gripper:.2f} on a 5 cm cube"
    state = _move(simulator, c + [0, 0, 0.2], 1.0)
    assert state.position("blue_cube")[2] > c[2] + 0.18, "the cube did not come up with the gripper"
    _move(simulator, np.array(box.position) + [0, 0, 0.2], 1.0)
    state = _move(simulator, np.array(box.position) + [0, 0, 0.2], 0.0)
    p = state.position("blue_cube")
    assert np.all(np.abs(p[:2] - box.position[:2]) < np.array(box.inner) / 2)
    assert p[2] == pytest.approx(box.wall_thickness + cube.size / 2, abs=0.005)


def test_closed_empty_gripper_reports_full_closure(simulator):
    simulator.control(np.array(simulator.scene.robot.home), 1.0)
    simulator.step(simulator.scene.substeps * 5)
    assert simulator.get_state().gripper > 0.95
    simulator.control(np.array(simulator.scene.robot.home), 0.0)
    simulator.step(simulator.scene.substeps * 5)
    assert simulator.get_state().gripper < 0.05


def test_resting_cubes_stay_put(simulator):
    simulator.step(simulator.scene.substeps * 20)
    state = simulator.get_state()
    for cube in simulator.scene.cubes:
        assert np.linalg.norm(state.position(cube.name) - cube.position) < 0.002


def test_segmentation_has_scene_objects_only(simulator):
    frame = simulator.render(128, 96, segmentation=True)
    assert frame.segmentation.shape == (96, 128)
    ids = set(np.unique(frame.segmentation).tolist())
    assert ids == {-1, *range(len(simulator.scene.objects))}
    assert {frame.seg_ids[i] for i in ids - {-1}} == {o.name for o in simulator.scene.objects}
    assert frame.camera.K[0, 2] == pytest.approx(63.5) and frame.camera.K[1, 2] == pytest.approx(47.5)


def test_the_rendered_arm_moves_with_the_joints(simulator):
    before = simulator.render().rgb.astype(int)
    state = simulator.get_state()
    state.joints[0] += 0.6
    simulator.set_state(state)
    after = simulator.render().rgb.astype(int)
    assert np.abs(after - before).sum(axis=2).astype(bool).mean() > 0.02


def test_set_object_pose_and_unknown_names(simulator):
    simulator.set_object_pose("red_cube", (0.6, 0.3, 0.025), (0, 0, 0, 1))
    assert np.allclose(simulator.get_state().position("red_cube"), (0.6, 0.3, 0.025))
    with pytest.raises(ConfigError):
        simulator.set_object_pose("left_box", (0, 0, 0), (0, 0, 0, 1))
    state = simulator.get_state()
    state.objects["purple_ball"] = state.objects["red_cube"]
    with pytest.raises(ConfigError):
        simulator.set_state(state)
    with pytest.raises(ConfigError):
        simulator.render(2048, 2048)


def test_two_instances_are_independent():
    a, b = MujocoSimulator(), MujocoSimulator()
    a.reset()
    b.reset()
    check_control_moves_arm(a)
    assert np.allclose(b.get_state().joints, b.scene.robot.home)
    assert a.render().rgb.shape == b.render().rgb.shape
    a.close()
    b.close()
