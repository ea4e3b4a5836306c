"""Kinematics, the scene after reset, and the 24 goals' success and labels: the same in every simulator."""

from __future__ import annotations

import numpy as np
import pytest

from poel_core import kinematics, success
from poel_core.goals import goal_suite
from poel_core.scene import DEFAULT_SCENE
from poel_core.simulator import Simulator
from poel_core.state import SimState

EE_TOLERANCE = 0.01  # m
OBJECT_TOLERANCE = 0.001  # m
INITIAL_HEIGHTS = {c.name: c.position[2] for c in DEFAULT_SCENE.cubes}


def joint_configurations() -> list[np.ndarray]:
    """Home, every goal's arm posture, and random configurations within the joint limits (seeded)."""
    robot = DEFAULT_SCENE.robot
    lo = np.array([lim[0] for lim in robot.joint_limits])
    hi = np.array([lim[1] for lim in robot.joint_limits])
    rng = np.random.default_rng(0)
    configs = [np.array(robot.home)] + [np.array(g.joints) for g in goal_suite()]
    return configs + [rng.uniform(0.8 * lo, 0.8 * hi) for _ in range(20)]


def end_effector(sim, joints: np.ndarray) -> np.ndarray:
    state = sim.reset(seed=0)
    state.joints = np.array(joints, dtype=float)
    sim.set_state(state)
    return sim.get_state().ee_position


def test_simulator_follows_the_protocol(sim):
    assert isinstance(sim, Simulator)
    assert sim.scene == DEFAULT_SCENE


# ------------------------------------------------------------------ kinematics
def test_end_effector_matches_core_kinematics(sim):
    for q in joint_configurations():
        err = np.linalg.norm(end_effector(sim, q) - kinematics.forward(q)[0])
        assert err <= EE_TOLERANCE, f"joints {np.round(q, 2).tolist()}: ee {err * 100:.1f} cm from the core FK"


def test_end_effector_agrees_between_simulators(pair):
    for q in joint_configurations():
        err = np.linalg.norm(end_effector(pair.sim_a, q) - end_effector(pair.sim_b, q))
        assert err <= EE_TOLERANCE, f"{pair.a} vs {pair.b} at {np.round(q, 2).tolist()}: {err * 100:.1f} cm"


def test_held_goal_postures_agree_after_a_second_of_physics(pair):
    """Teleported to each goal posture and held by the actuators, the end effectors stay together."""
    for goal in goal_suite():
        ee = []
        for _, sim in pair:
            sim.reset(seed=0)
            state = sim.get_state()
            state.joints = np.array(goal.joints)
            sim.set_state(state)
            sim.step(int(sim.scene.physics_hz))
            ee.append(sim.get_state().ee_position)
        err = np.linalg.norm(ee[0] - ee[1])
        assert err <= EE_TOLERANCE, f"{goal.name}: end effectors {err * 100:.1f} cm apart after 1 s"


# ------------------------------------------------------------------ scene
@pytest.mark.parametrize("seed", [0, 1, 7])
def test_reset_puts_objects_at_the_scene_positions(sim, seed):
    state = sim.reset(seed=seed)
    for cube in DEFAULT_SCENE.cubes:
        assert np.linalg.norm(state.position(cube.name) - cube.position) <= OBJECT_TOLERANCE
        yaw = cube.yaw
        assert np.allclose(np.abs(state.objects[cube.name].quat @ [0, 0, np.sin(yaw / 2), np.cos(yaw / 2)]), 1.0,
                           atol=1e-6), f"{cube.name} is not at its scene yaw"
    assert np.allclose(state.joints, DEFAULT_SCENE.robot.home, atol=1e-3)
    assert state.gripper == pytest.approx(DEFAULT_SCENE.robot.gripper_open, abs=0.02)


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_reset_agrees_between_simulators(pair, seed):
    a, b = pair.sim_a.reset(seed=seed), pair.sim_b.reset(seed=seed)
    assert set(a.objects) == set(b.objects), f"{pair.a} and {pair.b} report different objects"
    for name in a.objects:
        err = np.linalg.norm(a.position(name) - b.position(name))
        assert err <= OBJECT_TOLERANCE, f"{name}: {err * 1000:.2f} mm apart after reset({seed})"
    assert np.allclose(a.joints, b.joints, atol=1e-3)
    assert np.linalg.norm(a.ee_position - b.ee_position) <= EE_TOLERANCE


def test_resting_objects_stay_within_a_millimetre(pair):
    """One second of physics from reset: nothing the scene built drifts apart."""
    states = []
    for _, sim in pair:
        sim.reset(seed=0)
        sim.step(int(sim.scene.physics_hz))
        states.append(sim.get_state())
    for cube in DEFAULT_SCENE.cubes:
        err = np.linalg.norm(states[0].position(cube.name) - states[1].position(cube.name))
        assert err <= OBJECT_TOLERANCE, f"{cube.name}: {err * 1000:.2f} mm apart after resting 1 s"


# ------------------------------------------------------------------ goals
def goal_outcome(sim, goal) -> tuple[bool, dict, SimState]:
    sim.reset(seed=0)
    sim.set_state(goal.target_state(sim.scene))
    state = sim.get_state()
    return goal.success(state, sim.scene), success.labels(state, INITIAL_HEIGHTS), state


@pytest.mark.parametrize("goal", goal_suite(), ids=lambda g: g.name)
def test_goal_target_state_succeeds(sim, goal):
    ok, labels, state = goal_outcome(sim, goal)
    assert ok, f"{goal.name}: the simulator's copy of the target state does not achieve it"
    assert labels == success.labels(goal.target_state(), INITIAL_HEIGHTS)


def test_all_goals_give_the_same_success_and_labels(pair):
    for goal in goal_suite():
        ok_a, labels_a, state_a = goal_outcome(pair.sim_a, goal)
        ok_b, labels_b, state_b = goal_outcome(pair.sim_b, goal)
        assert ok_a == ok_b, f"{goal.name}: success {pair.a}={ok_a}, {pair.b}={ok_b}"
        assert labels_a == labels_b, f"{goal.name}: labels differ: {labels_a} vs {labels_b}"
        # and every other goal is judged the same on this state too
        others_a = [g.name for g in goal_suite() if g.success(state_a)]
        others_b = [g.name for g in goal_suite() if g.success(state_b)]
        assert others_a == others_b, f"{goal.name}: goals achieved differ: {others_a} vs {others_b}"


# ------------------------------------------------------------------ camera
@pytest.mark.parametrize("size", [(64, 64), (128, 96)])
def test_camera_parameters_agree(pair, size):
    ca, cb = pair.sim_a.camera(*size), pair.sim_b.camera(*size)
    assert (ca.width, ca.height) == (cb.width, cb.height) == size
    assert np.allclose(ca.world_to_camera, cb.world_to_camera, atol=1e-6), "different camera poses"
    assert np.allclose(np.diag(ca.K), np.diag(cb.K), rtol=1e-6), "different focal lengths"
    # principal points may differ by how a renderer samples pixels (see the image tests), never by more than 1 px
    assert np.all(np.abs(ca.K[:2, 2] - cb.K[:2, 2]) <= 1.0)
