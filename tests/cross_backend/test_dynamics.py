"""Dynamics, loosely: the same scripted manipulation succeeds, and ends alike, in every simulator.

Physics engines differ in contact and friction models, so only outcomes
are compared: which goals succeed, where a placed or dropped cube comes to
rest, and whether a gripper holds a cube. Where a finer figure differs by
design, the test says so as an xfail.
"""

from __future__ import annotations

import numpy as np
import pytest

from poel_core import success
from poel_core.env import TabletopEnv
from poel_core.goals import get_goal
from poel_core.scene import DEFAULT_SCENE
from poel_core.scripted import attempt

SCRIPTED = ["place_blue_left_box_over", "place_green_right_box_home", "push_green_1", "reach_blue"]
PUSHES = ["push_green_0", "push_green_1", "push_blue_2", "push_blue_3"]


@pytest.fixture
def env(simulators, sim_name):
    e = TabletopEnv(simulators(sim_name), obs_mode="state")
    return e  # the simulator is shared; the session fixture closes it


def pair_envs(pair) -> list[TabletopEnv]:
    return [TabletopEnv(sim, obs_mode="state") for _, sim in pair]


@pytest.mark.parametrize("goal", SCRIPTED)
def test_scripted_goal_succeeds(env, goal):
    result = attempt(env, get_goal(goal))
    assert result.success, f"{goal}: the scripted controller failed"
    assert result.plan_steps < env.episode_length


def test_scripted_pick_and_place_ends_alike(pair):
    for name in ("place_blue_left_box_over", "place_green_right_box_home"):
        goal = get_goal(name)
        a, b = (attempt(e, goal) for e in pair_envs(pair))
        assert a.success and b.success, f"{name}: {pair.a}={a.success}, {pair.b}={b.success}"
        pa, pb = a.final_state.position(goal.object), b.final_state.position(goal.object)
        assert np.linalg.norm(pa - pb) < 0.03, f"{name}: the cube rests {np.linalg.norm(pa - pb):.3f} m apart"
        assert abs(pa[2] - pb[2]) < 0.005, "both cubes rest on the box floor"


def test_scripted_pushes_succeed_in_both(pair):
    envs = pair_envs(pair)
    for name in PUSHES:
        outcomes = [attempt(e, get_goal(name)).success for e in envs]
        assert outcomes == [True, True], f"{name}: {pair.a}={outcomes[0]}, {pair.b}={outcomes[1]}"


@pytest.mark.xfail(
    reason="known difference: after the pusher stops, the cube slides on by different amounts "
    "(contact and friction models differ; up to 10 cm between MuJoCo and PyBullet, both inside the push radius)",
    strict=False,
)
def test_pushed_cubes_end_within_3_cm(pair):
    envs = pair_envs(pair)
    for name in PUSHES:
        goal = get_goal(name)
        pa, pb = (attempt(e, goal).final_state.position(goal.object) for e in envs)
        assert np.linalg.norm(pa - pb) < 0.03, f"{name}: pushed cubes {np.linalg.norm(pa - pb):.3f} m apart"


def test_open_loop_actions_move_the_arm_alike(pair):
    """The same 30 random actions: the measured joints never drift more than 0.1 rad apart."""
    actions = np.random.default_rng(0).uniform(-1, 1, (30, 5)).astype(np.float32)
    traces = []
    for env in pair_envs(pair):
        env.reset(seed=0)
        traces.append(np.array([env.step(a)[4]["state"]["joints"] for a in actions]))  # (30, 7)
    worst = np.abs(traces[0] - traces[1]).max()
    assert worst < 0.1, f"joints drift {worst:.3f} rad apart under the same actions"


def _hold_cube(sim, cube: str) -> float:
    """Close the gripper around ``cube`` at rest; returns the reported closure."""
    from poel_core import kinematics

    c = np.array(DEFAULT_SCENE.cube(cube).position)
    for point, closure in ((c + [0, 0, 0.12], 0.0), (c + [0, 0, 0.015], 0.0), (c + [0, 0, 0.015], 1.0)):
        sim.control(kinematics.inverse(point, sim.scene.robot), closure)
        sim.step(int(sim.scene.physics_hz))
    return sim.get_state().gripper


def test_gripper_reports_a_held_cube_between_open_and_closed(sim):
    closure = _hold_cube(sim, "blue_cube")
    assert 0.15 < closure < 0.85, f"closure {closure:.2f} while holding a 5 cm cube"
    sim.control(np.array(sim.scene.robot.home), 1.0)  # lift the cube: the gripper still holds it
    sim.step(int(sim.scene.physics_hz))
    state = sim.get_state()
    assert state.position("blue_cube")[2] > DEFAULT_SCENE.cube("blue_cube").position[2] + 0.1
    assert 0.15 < state.gripper < 0.85
    sim.reset(seed=0)
    sim.control(np.array(sim.scene.robot.home), 1.0)
    sim.step(int(sim.scene.physics_hz))
    assert sim.get_state().gripper > 0.9, "an empty gripper must close fully"


@pytest.mark.xfail(
    reason="known difference: the jaws differ (PyBullet's SDF gripper has hinged fingers, MuJoCo's slides), so "
    "the closure at which a 5 cm cube stops them differs",
    strict=False,
)
def test_held_cube_closures_agree_within_a_tenth(pair):
    closures = [_hold_cube(sim, "blue_cube") for _, sim in pair]
    assert abs(closures[0] - closures[1]) < 0.1, f"closures {closures}"


@pytest.mark.parametrize("box", [b.name for b in DEFAULT_SCENE.boxes])
def test_dropped_cube_rests_on_the_box_floor(pair, box):
    spec = DEFAULT_SCENE.box(box)
    drop = np.array(spec.position) + np.array([0.02, -0.01, 0.15])
    rest = []
    for _, sim in pair:
        sim.reset(seed=0)
        sim.set_object_pose("green_cube", drop, (0.0, 0.0, 0.0, 1.0))
        sim.step(int(1.5 * sim.scene.physics_hz))
        state = sim.get_state()
        assert success.place_success(state, "green_cube", box)
        rest.append(state.position("green_cube"))
    floor = spec.position[2] + spec.wall_thickness + DEFAULT_SCENE.cube("green_cube").size / 2
    assert all(abs(p[2] - floor) < 0.003 for p in rest), f"rest heights {[p[2] for p in rest]}, floor {floor}"
    assert np.linalg.norm(rest[0] - rest[1]) < 0.01
