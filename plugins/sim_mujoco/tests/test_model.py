"""The generated MJCF: kinematics identical to the core's, limits and actuators from the scene data."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from poel_sim_mujoco import mjcf
from poel_sim_mujoco.camera import camera_params, look_at_axes
from poel_task_tabletop import kinematics
from poel_task_tabletop.scene import DEFAULT_SCENE


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_string(mjcf.build_mjcf(DEFAULT_SCENE))


def test_end_effector_site_is_the_core_forward_kinematics(model):
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    lo = np.array([lim[0] for lim in DEFAULT_SCENE.robot.joint_limits])
    hi = np.array([lim[1] for lim in DEFAULT_SCENE.robot.joint_limits])
    for _ in range(50):
        q = rng.uniform(lo, hi)
        data.qpos[:7] = q
        mujoco.mj_kinematics(model, data)
        pos, R = kinematics.forward(q)
        assert np.allclose(data.site("ee").xpos, pos, atol=1e-9)
        assert np.allclose(data.xmat[model.body("link7").id].reshape(3, 3), R, atol=1e-9)


def test_end_effector_offsets_are_read_when_building():
    model = mujoco.MjModel.from_xml_string(mjcf.build_mjcf(DEFAULT_SCENE, ee_offset=0.2, ee_lateral=0.0))
    data = mujoco.MjData(model)
    q = np.array(DEFAULT_SCENE.robot.home)
    data.qpos[:7] = q
    mujoco.mj_kinematics(model, data)
    assert np.allclose(data.site("ee").xpos, kinematics.forward(q, 0.2, 0.0)[0], atol=1e-9)
    assert not np.allclose(data.site("ee").xpos, kinematics.forward(q)[0], atol=1e-3)


def test_joint_limits_timestep_and_actuators_come_from_the_scene(model):
    robot = DEFAULT_SCENE.robot
    for i, (lo, hi) in enumerate(robot.joint_limits):
        joint = model.joint(f"joint{i + 1}")
        assert np.allclose(joint.range, (lo, hi)) and joint.type[0] == mujoco.mjtJoint.mjJNT_HINGE
        assert np.allclose(model.jnt_axis[joint.id], (0, 0, 1))
        assert np.allclose(model.actuator(f"joint{i + 1}").ctrlrange, (lo, hi))
    assert model.opt.timestep == pytest.approx(1.0 / DEFAULT_SCENE.physics_hz)
    assert model.nu == robot.joint_count + 2


def test_cubes_and_boxes_have_the_scene_sizes(model):
    for cube in DEFAULT_SCENE.cubes:
        geom = model.geom(cube.name)
        assert np.allclose(geom.size, cube.size / 2) and geom.type[0] == mujoco.mjtGeom.mjGEOM_BOX
        assert model.body(cube.name).mass[0] == pytest.approx(cube.mass)
    for box in DEFAULT_SCENE.boxes:
        floor = model.geom(f"{box.name}/floor")
        top = model.geom_pos[floor.id][2] + floor.size[2]
        assert top == pytest.approx(box.wall_thickness)
        wall = model.geom(f"{box.name}/wall_px")
        inner_edge = model.geom_pos[wall.id][0] - wall.size[0]
        assert inner_edge == pytest.approx(box.inner[0] / 2)
        assert 2 * wall.size[2] == pytest.approx(box.wall_height)


def test_camera_pose_and_field_of_view(model):
    spec = DEFAULT_SCENE.camera
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cam = model.camera("scene")
    assert cam.fovy[0] == pytest.approx(spec.fovy_deg)
    assert np.allclose(data.cam_xpos[cam.id], spec.eye)
    forward = -data.cam_xmat[cam.id].reshape(3, 3)[:, 2]  # MuJoCo cameras look along -z
    assert np.allclose(forward, look_at_axes(spec)[2], atol=1e-9)
    params = camera_params(spec)
    uv = params.project(np.array([spec.target]))[0]
    assert np.allclose(uv[:2], [(spec.width - 1) / 2, (spec.height - 1) / 2])
    assert uv[2] == pytest.approx(np.linalg.norm(np.subtract(spec.target, spec.eye)))
