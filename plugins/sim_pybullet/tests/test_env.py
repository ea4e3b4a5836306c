"""poel/Tabletop-v0 on the PyBullet backend: API, determinism, limits, starts, physics of placing."""

from __future__ import annotations

import numpy as np
import pytest
from poel_task_tabletop import success
from poel_task_tabletop import thresholds as T
from poel_task_tabletop.env import TabletopEnv
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import ConfigError
from poel_core.state import SimState


@pytest.fixture(scope="module")
def env():
    e = TabletopEnv("pybullet", obs_mode="state")
    yield e
    e.close()


def test_info_carries_ground_truth(env):
    _, info = env.reset(seed=0)
    state = SimState.from_dict(info["state"])
    assert np.allclose(state.joints, DEFAULT_SCENE.robot.home, atol=0.02)
    for cube in DEFAULT_SCENE.cubes:
        assert np.allclose(info["object_positions"][cube.name], cube.position, atol=0.005)
        assert len(info["state"]["objects"][cube.name]["quat"]) == 4
        assert set(info["labels"][cube.name]) == {"proximity", "lifting"}
    assert info["ee_position"].shape == (3,)


def _rollout(env, seed, steps=30):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace = [obs]
    for _ in range(steps):
        obs, *_ = env.step(rng.uniform(-1, 1, 5).astype(np.float32))
        trace.append(obs)
    return trace


def test_determinism_pixels():
    e = TabletopEnv("pybullet", obs_mode="pixels")
    try:
        a, b = _rollout(e, 7), _rollout(e, 7)
        for x, y in zip(a, b, strict=True):
            assert np.array_equal(x["image"], y["image"]) and np.array_equal(x["proprio"], y["proprio"])
        c = _rollout(e, 8)
        assert not np.array_equal(a[-1]["proprio"], c[-1]["proprio"])  # the actions matter
    finally:
        e.close()


def test_determinism_across_instances(env):
    other = TabletopEnv("pybullet", obs_mode="state")
    try:
        a, b = _rollout(env, 3), _rollout(other, 3)
        assert all(np.array_equal(x["objects"], y["objects"]) for x, y in zip(a, b, strict=True))
        assert all(np.array_equal(x["proprio"], y["proprio"]) for x, y in zip(a, b, strict=True))
    finally:
        other.close()


def test_action_limits(env):
    robot = DEFAULT_SCENE.robot
    assert env.action_space.shape == (5,) and np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    env.reset(seed=0)
    q0 = np.array(env.sim.get_state().joints)
    env.step(np.array([1.0, 0, 0, 0, -1], dtype=np.float32))
    q1 = np.array(env.sim.get_state().joints)
    assert abs(q1[0] - q0[0]) <= robot.max_delta + 0.02  # one step moves a joint at most max_delta
    assert abs(q1[0] - q0[0]) > 0.5 * robot.max_delta
    # actions beyond [-1, 1] are clipped: the same motion as +-1
    env.reset(seed=0)
    env.step(np.array([50.0, 0, 0, 0, -1], dtype=np.float32))
    assert np.allclose(env.sim.get_state().joints, q1, atol=1e-9)
    # the fixed joints stay fixed and limits hold under saturated actions
    env.reset(seed=0)
    for _ in range(60):
        _, _, _, _, info = env.step(np.array([1, 1, -1, 1, 1], dtype=np.float32))
    q = np.array(info["state"]["joints"])
    assert np.allclose(q[list(robot.fixed_joints)], 0.0, atol=0.02)
    lo = np.array([lim[0] for lim in robot.joint_limits])
    hi = np.array([lim[1] for lim in robot.joint_limits])
    assert np.all(q >= lo - 0.02) and np.all(q <= hi + 0.02)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(4))


def test_gripper_command_closes(env):
    env.reset(seed=0)
    for _ in range(5):
        _, _, _, _, info = env.step(np.array([0, 0, 0, 0, 1], dtype=np.float32))
    assert info["state"]["gripper"] > 0.9
    for _ in range(5):
        _, _, _, _, info = env.step(np.array([0, 0, 0, 0, -1], dtype=np.float32))
    assert info["state"]["gripper"] < 0.1


def test_episode_truncates():
    e = TabletopEnv("pybullet", obs_mode="state", episode_length=5)
    try:
        e.reset(seed=0)
        flags = [e.step(np.zeros(5, dtype=np.float32))[3] for _ in range(5)]
        assert flags == [False] * 4 + [True]
    finally:
        e.close()


@pytest.mark.parametrize("obj", ["red_cube", "green_cube", "blue_cube"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_near_object_start(env, obj, seed):
    _, info = env.reset(seed=seed, options={"init": "near", "object": obj})
    state = SimState.from_dict(info["state"])
    dist = np.linalg.norm(state.ee_position - state.position(obj))
    assert dist <= 0.15  # the bound; the core's NEAR_START_RADIUS is tighter
    assert dist <= T.NEAR_START_RADIUS + 0.01
    assert info["labels"][obj]["proximity"]
    # the cubes were not knocked over by the teleport
    for cube in DEFAULT_SCENE.cubes:
        assert np.linalg.norm(state.position(cube.name) - np.array(cube.position)) < 0.01
    # the measured end effector agrees with the simulator's fingertips after a physics step
    env.step(np.array([0, 0, 0, 0, -1], dtype=np.float32))
    assert np.linalg.norm(env.sim.get_state().ee_position - state.ee_position) < 0.02


def test_near_start_is_seeded(env):
    a = env.reset(seed=5, options={"init": "near"})[1]["state"]["joints"]
    b = env.reset(seed=5, options={"init": "near"})[1]["state"]["joints"]
    assert a == b


def test_bad_reset_options(env):
    with pytest.raises(ConfigError, match="unknown object"):
        env.reset(seed=0, options={"init": "near", "object": "purple_cube"})
    with pytest.raises(ConfigError, match="unknown reset init"):
        env.reset(seed=0, options={"init": "upside_down"})


@pytest.mark.parametrize("box", ["left_box", "right_box"])
def test_cube_dropped_in_box_counts_as_inside(env, box):
    env.reset(seed=0)
    spec = DEFAULT_SCENE.box(box)
    drop = np.array(spec.position) + np.array([0.02, -0.01, 0.15])
    env.sim.set_object_pose("blue_cube", drop, (0.0, 0.0, 0.0, 1.0))
    for _ in range(15):  # 1.5 s: fall, bounce, settle
        _, _, _, _, info = env.step(np.array([0, 0, 0, 0, -1], dtype=np.float32))
    state = SimState.from_dict(info["state"])
    pos = state.position("blue_cube")
    assert abs(pos[2] - (spec.position[2] + spec.wall_thickness + 0.025)) < 0.005  # resting on the box floor
    assert success.place_success(state, "blue_cube", box)
    other = "right_box" if box == "left_box" else "left_box"
    assert not success.place_success(state, "blue_cube", other)


def test_cube_on_the_wall_rim_is_not_inside(env):
    env.reset(seed=0)
    spec = DEFAULT_SCENE.box("left_box")
    outside = np.array(spec.position) + np.array([spec.inner[0] / 2 + 0.06, 0.0, 0.03])
    env.sim.set_object_pose("green_cube", outside, (0.0, 0.0, 0.0, 1.0))
    for _ in range(10):
        _, _, _, _, info = env.step(np.zeros(5, dtype=np.float32))
    assert not success.place_success(SimState.from_dict(info["state"]), "green_cube", "left_box")


def test_fallen_cube_is_put_back(env):
    env.reset(seed=0)
    env.sim.set_object_pose("red_cube", (1.3, 0.0, 0.2), (0.0, 0.0, 0.0, 1.0))
    _, _, _, _, info = env.step(np.zeros(5, dtype=np.float32))
    env.step(np.zeros(5, dtype=np.float32))
    pos = env.sim.get_state().position("red_cube")
    assert np.linalg.norm(pos - np.array(DEFAULT_SCENE.cube("red_cube").position)) < 0.01


def test_reset_forgets_a_contact_rich_episode():
    """After grasping and placing a cube, reset gives exactly what a fresh environment gives."""
    from poel_task_tabletop.goals import get_goal
    from poel_task_tabletop.scripted import attempt

    used, fresh = TabletopEnv("pybullet", obs_mode="state"), TabletopEnv("pybullet", obs_mode="state")
    try:
        assert attempt(used, get_goal("place_blue_right_box_over")).success
        a, b = _rollout(used, 11, steps=60), _rollout(fresh, 11, steps=60)
        for x, y in zip(a, b, strict=True):
            assert np.array_equal(x["proprio"], y["proprio"]) and np.array_equal(x["objects"], y["objects"])
    finally:
        used.close(), fresh.close()
