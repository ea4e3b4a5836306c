"""The cross-backend checks: a simulator against the tabletop task and against the PyBullet reference.

A simulator package runs them with one subclass naming its registry entry::

    from poel_task_tabletop.testing import CrossBackendConformance

    class TestMineAgainstPyBullet(CrossBackendConformance):
        simulator_name = "mine"
        known_gaps = {"test_pushed_cubes_end_within_3_cm": "our friction model differs"}

``TaskConformance`` holds one simulator to the task's reference (kinematics,
scene data, camera projection, the 24 goals, the scripted controller,
gymnasium's vector envs). ``CrossBackendConformance`` adds the pair checks:
the same state, the same actions and the same scripted manipulation give
the same positions, images, labels and outcomes as in PyBullet. Physics
engines differ in contact and friction models, so dynamics are compared by
outcome; a difference that is known and accepted is declared in
``known_gaps`` and becomes a strict xfail.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from poel_core.simulator import Simulator
from poel_core.state import SimState

from .. import kinematics, success
from ..blind import blind_attempt
from ..env import TabletopEnv
from ..goals import get_goal, goal_suite
from ..scene import DEFAULT_SCENE
from ..scripted import attempt
from .pairs import Pair, PairFixtures, SimulatorFixtures

EE_TOLERANCE = 0.01  # m
OBJECT_TOLERANCE = 0.001  # m
CENTROID_TOLERANCE = 2.0  # px at 64x64
PARKED_JOINT0 = 2.9  # rad: the arm turned to face away from the camera
HIDDEN_FRACTION = 0.1  # an object with 10% fewer pixels than with the arm parked is hidden by the arm
INITIAL_HEIGHTS = {c.name: c.position[2] for c in DEFAULT_SCENE.cubes}
NAMES = [o.name for o in DEFAULT_SCENE.objects]
LAYOUTS = [None, *goal_suite()]  # None: the reset scene
SCRIPTED = ["place_blue_left_box_over", "place_green_right_box_home", "push_green_1", "reach_blue"]
PUSHES = ["push_green_0", "push_green_1", "push_blue_2", "push_blue_3"]
ENV_ID = "poel_task_tabletop:poel/Tabletop-v0"  # gymnasium 1.x loads no entry points: the module prefix registers it
SHORT = 4  # episode length of the vector-env checks: autoreset is reached in a few steps
needs_images = pytest.mark.needs("depth", "segmentation")


# ------------------------------------------------------------------ helpers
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


def goal_outcome(sim, goal) -> tuple[bool, dict, SimState]:
    sim.reset(seed=0)
    sim.set_state(goal.target_state(sim.scene))
    state = sim.get_state()
    return goal.success(state, sim.scene), success.labels(state, INITIAL_HEIGHTS), state


def layout_id(goal) -> str:
    return "reset" if goal is None else goal.name


def render(sim, goal, parked: bool):
    """Frame (64x64, depth + segmentation) of ``goal``'s target state (or the reset scene)."""
    state = sim.reset(seed=0) if goal is None else goal.target_state(sim.scene)
    if parked:
        state.joints = np.array(DEFAULT_SCENE.robot.home)
        state.joints[0] = PARKED_JOINT0
    sim.set_state(state)
    return sim.render(depth=True, segmentation=True)


def centroid(frame, name: str) -> tuple[np.ndarray, int]:
    mask = frame.mask(name)
    ys, xs = np.nonzero(mask)
    return (np.array([xs.mean(), ys.mean()]) if len(xs) else np.full(2, np.nan)), int(mask.sum())


def hidden_by_arm(sim, goal) -> tuple[object, set[str]]:
    """The goal image's frame and the objects the arm hides (>10% fewer pixels than with the arm parked)."""
    parked, frame = render(sim, goal, parked=True), render(sim, goal, parked=False)
    hidden = {n for n in NAMES if centroid(frame, n)[1] < (1 - HIDDEN_FRACTION) * centroid(parked, n)[1]}
    return frame, hidden


def object_points(frame, name: str) -> np.ndarray:
    """World points (N, 3) of an object's pixels, lifted with the frame's own depth and camera."""
    ys, xs = np.nonzero(frame.mask(name))
    return np.array([frame.camera.unproject(u, v, frame.depth[v, u]) for u, v in zip(xs, ys, strict=True)])


def hold_cube(sim, cube: str) -> float:
    """Close the gripper around ``cube`` at rest; returns the reported closure."""
    c = np.array(DEFAULT_SCENE.cube(cube).position)
    for point, closure in ((c + [0, 0, 0.12], 0.0), (c + [0, 0, 0.015], 0.0), (c + [0, 0, 0.015], 1.0)):
        sim.control(kinematics.inverse(point, sim.scene.robot), closure)
        sim.step(int(sim.scene.physics_hz))
    return sim.get_state().gripper


def pair_envs(pair: Pair, obs_mode: str = "state") -> list[TabletopEnv]:
    return [TabletopEnv(sim, obs_mode=obs_mode) for _, sim in pair]


def vector_rollout(sim: str, mode: str, actions: np.ndarray) -> tuple[list[dict[str, np.ndarray]], np.ndarray]:
    """Observations and truncation flags of a 2-env vector env over ``actions`` (steps, 2, 5)."""
    env = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode=mode, sim=sim, obs_mode="state",
                       episode_length=SHORT, max_episode_steps=SHORT)
    try:
        assert env.num_envs == 2 and env.action_space.shape == (2, 5)
        obs, info = env.reset(seed=[3, 4])
        assert obs["proprio"].shape == (2, 8) and obs["objects"].shape == (2, 3, 7)
        assert info["labels"] is not None  # the env's info dicts come through the vector env
        observations, truncated = [obs], []
        for a in actions:
            obs, reward, terminated, trunc, info = env.step(a)
            assert reward.shape == (2,) and not terminated.any()
            observations.append(obs)
            truncated.append(trunc)
        return observations, np.array(truncated)
    finally:
        env.close()


# ------------------------------------------------------------------ one simulator against the task
class TaskConformance(SimulatorFixtures):
    """One simulator against the tabletop task: kinematics, scene, goals, camera, scripted control, gymnasium."""

    def test_simulator_follows_the_protocol(self, sim):
        assert isinstance(sim, Simulator)
        assert sim.scene == DEFAULT_SCENE

    def test_end_effector_matches_core_kinematics(self, sim):
        for q in joint_configurations():
            err = np.linalg.norm(end_effector(sim, q) - kinematics.forward(q)[0])
            assert err <= EE_TOLERANCE, f"joints {np.round(q, 2).tolist()}: ee {err * 100:.1f} cm from the task's FK"

    @pytest.mark.parametrize("seed", [0, 1, 7])
    def test_reset_puts_objects_at_the_scene_positions(self, sim, seed):
        state = sim.reset(seed=seed)
        for cube in DEFAULT_SCENE.cubes:
            assert np.linalg.norm(state.position(cube.name) - cube.position) <= OBJECT_TOLERANCE
            yaw = cube.yaw
            assert np.allclose(np.abs(state.objects[cube.name].quat @ [0, 0, np.sin(yaw / 2), np.cos(yaw / 2)]),
                               1.0, atol=1e-6), f"{cube.name} is not at its scene yaw"
        assert np.allclose(state.joints, DEFAULT_SCENE.robot.home, atol=1e-3)
        assert state.gripper == pytest.approx(DEFAULT_SCENE.robot.gripper_open, abs=0.02)

    @pytest.mark.parametrize("goal", goal_suite(), ids=lambda g: g.name)
    def test_goal_target_state_succeeds(self, sim, goal):
        ok, labels, state = goal_outcome(sim, goal)
        assert ok, f"{goal.name}: the simulator's copy of the target state does not achieve it"
        assert labels == success.labels(goal.target_state(), INITIAL_HEIGHTS)

    @needs_images
    @pytest.mark.parametrize("goal", LAYOUTS, ids=layout_id)
    def test_cube_masks_match_the_camera_projection(self, sim, goal):
        frame = render(sim, goal, parked=True)
        state = sim.get_state()
        for cube in DEFAULT_SCENE.cubes:
            c, area = centroid(frame, cube.name)
            assert area > 0, f"{cube.name} is not visible"
            uv = frame.camera.project(state.position(cube.name)[None])[0, :2]
            assert np.all(np.abs(c - uv) < 3.0), f"{cube.name}: centroid {c.round(1)} vs projection {uv.round(1)}"

    @needs_images
    def test_depth_lifts_cube_pixels_onto_the_cube(self, sim):
        frame = render(sim, None, parked=True)
        for cube in DEFAULT_SCENE.cubes:
            c, s = np.cos(cube.yaw), np.sin(cube.yaw)
            local = (object_points(frame, cube.name) - cube.position) @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
            assert np.all(np.abs(local) <= cube.size / 2 + 0.003), f"{cube.name}: depth pixels off the cube"
            assert np.all(np.abs(local).max(axis=1) >= cube.size / 2 - 0.003), f"{cube.name}: depth inside the cube"

    @pytest.mark.parametrize("goal", SCRIPTED)
    def test_scripted_goal_succeeds(self, sim, goal):
        env = TabletopEnv(sim, obs_mode="state")
        result = attempt(env, get_goal(goal))
        assert result.success, f"{goal}: the scripted controller failed"
        assert result.plan_steps < env.episode_length

    def test_an_episode_does_not_depend_on_the_ones_before(self, sim_name):
        """A reset forgets the last episode: the same push ends alike on a fresh build and after other contacts.

        Evaluation runs every goal's episodes one after another in one
        simulator; state a reset leaves behind (a physics engine's contact
        cache) makes an outcome depend on the goal evaluated before it.
        """
        env = TabletopEnv(sim_name, obs_mode="state")
        goal = get_goal("push_blue_3")
        try:
            first = attempt(env, goal).final_state
            for other in ("push_green_1", "place_blue_left_box_over", "push_blue_3"):
                attempt(env, get_goal(other))
            again = attempt(env, goal).final_state
        finally:
            env.close()
        assert np.allclose(again.joints, first.joints, atol=1e-6)
        for cube in DEFAULT_SCENE.cubes:
            gap = np.linalg.norm(again.position(cube.name) - first.position(cube.name))
            assert gap <= 1e-6, f"{cube.name} ends {gap * 100:.2f} cm from where the first episode left it"

    def test_gripper_reports_a_held_cube_between_open_and_closed(self, sim):
        closure = hold_cube(sim, "blue_cube")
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

    def test_spec_carries_the_episode_length(self, sim_name):
        env = gym.make(ENV_ID, sim=sim_name, obs_mode="state")
        try:
            assert env.spec.max_episode_steps == DEFAULT_SCENE.episode_length == env.unwrapped.episode_length
            assert isinstance(env.unwrapped, TabletopEnv)
        finally:
            env.close()

    def test_time_limit_and_env_truncate_on_the_same_step(self, sim_name):
        env = gym.make(ENV_ID, sim=sim_name, obs_mode="state", episode_length=SHORT, max_episode_steps=SHORT)
        try:
            assert env.spec.max_episode_steps == SHORT
            env.reset(seed=0)
            flags = [env.step(np.zeros(5, np.float32))[3] for _ in range(SHORT)]
            assert flags == [False] * (SHORT - 1) + [True]
        finally:
            env.close()

    @pytest.mark.parametrize("mode", ["sync", "async"])
    def test_make_vec(self, sim_name, mode):
        """Each sub-env moves with its own actions, truncates at the episode length, autoresets, and matches
        the single env stepped by hand (so vectorising changes nothing)."""
        rng = np.random.default_rng(0)
        actions = rng.uniform(-1, 1, (SHORT + 2, 2, 5)).astype(np.float32)
        observations, truncated = vector_rollout(sim_name, mode, actions)
        assert truncated[SHORT - 1].all() and not truncated[: SHORT - 1].any()
        assert not np.allclose(observations[SHORT - 1]["proprio"][0], observations[SHORT - 1]["proprio"][1])
        # gymnasium's next-step autoreset: the step after truncation returns the first observation of a new episode
        assert np.allclose(observations[SHORT + 1]["proprio"], observations[0]["proprio"], atol=1e-4)
        single = TabletopEnv(sim_name, obs_mode="state", episode_length=SHORT)
        try:
            obs, _ = single.reset(seed=4)
            for a in actions[: SHORT - 1]:
                obs, *_ = single.step(a[1])
            assert np.allclose(obs["proprio"], observations[SHORT - 1]["proprio"][1], atol=1e-5)
        finally:
            single.close()


# ------------------------------------------------------------------ the pair: candidate and reference
class CrossBackendConformance(TaskConformance, PairFixtures):
    """The task checks, and the candidate against PyBullet: same state, same actions, same outcomes."""

    # ---------------------------------------------------------------- kinematics and scene
    def test_end_effector_agrees_between_simulators(self, pair):
        for q in joint_configurations():
            err = np.linalg.norm(end_effector(pair.sim_a, q) - end_effector(pair.sim_b, q))
            assert err <= EE_TOLERANCE, f"{pair.a} vs {pair.b} at {np.round(q, 2).tolist()}: {err * 100:.1f} cm"

    def test_held_goal_postures_agree_after_a_second_of_physics(self, pair):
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

    @pytest.mark.parametrize("seed", [0, 1, 7])
    def test_reset_agrees_between_simulators(self, pair, seed):
        a, b = pair.sim_a.reset(seed=seed), pair.sim_b.reset(seed=seed)
        assert set(a.objects) == set(b.objects), f"{pair.a} and {pair.b} report different objects"
        for name in a.objects:
            err = np.linalg.norm(a.position(name) - b.position(name))
            assert err <= OBJECT_TOLERANCE, f"{name}: {err * 1000:.2f} mm apart after reset({seed})"
        assert np.allclose(a.joints, b.joints, atol=1e-3)
        assert np.linalg.norm(a.ee_position - b.ee_position) <= EE_TOLERANCE

    def test_resting_objects_stay_within_a_millimetre(self, pair):
        """One second of physics from reset: nothing the scene built drifts apart."""
        states = []
        for _, sim in pair:
            sim.reset(seed=0)
            sim.step(int(sim.scene.physics_hz))
            states.append(sim.get_state())
        for cube in DEFAULT_SCENE.cubes:
            err = np.linalg.norm(states[0].position(cube.name) - states[1].position(cube.name))
            assert err <= OBJECT_TOLERANCE, f"{cube.name}: {err * 1000:.2f} mm apart after resting 1 s"

    def test_all_goals_give_the_same_success_and_labels(self, pair):
        for goal in goal_suite():
            ok_a, labels_a, state_a = goal_outcome(pair.sim_a, goal)
            ok_b, labels_b, state_b = goal_outcome(pair.sim_b, goal)
            assert ok_a == ok_b, f"{goal.name}: success {pair.a}={ok_a}, {pair.b}={ok_b}"
            assert labels_a == labels_b, f"{goal.name}: labels differ: {labels_a} vs {labels_b}"
            # and every other goal is judged the same on this state too
            others_a = [g.name for g in goal_suite() if g.success(state_a)]
            others_b = [g.name for g in goal_suite() if g.success(state_b)]
            assert others_a == others_b, f"{goal.name}: goals achieved differ: {others_a} vs {others_b}"

    @pytest.mark.parametrize("size", [(64, 64), (128, 96)])
    def test_camera_parameters_agree(self, pair, size):
        ca, cb = pair.sim_a.camera(*size), pair.sim_b.camera(*size)
        assert (ca.width, ca.height) == (cb.width, cb.height) == size
        assert np.allclose(ca.world_to_camera, cb.world_to_camera, atol=1e-6), "different camera poses"
        assert np.allclose(np.diag(ca.K), np.diag(cb.K), rtol=1e-6), "different focal lengths"
        # principal points may differ by how a renderer samples pixels (see the image checks), by at most 1 px
        assert np.all(np.abs(ca.K[:2, 2] - cb.K[:2, 2]) <= 1.0)

    # ---------------------------------------------------------------- images
    @needs_images
    @pytest.mark.parametrize("goal", LAYOUTS, ids=layout_id)
    def test_unoccluded_objects_are_in_the_same_place(self, pair, goal):
        """With the arm parked behind the base nothing hides the objects: centroids agree within 2 px."""
        fa, fb = render(pair.sim_a, goal, parked=True), render(pair.sim_b, goal, parked=True)
        for name in NAMES:
            (ca, area_a), (cb, area_b) = centroid(fa, name), centroid(fb, name)
            assert (area_a > 0) == (area_b > 0), f"{name}: visible in only one of {pair.a}, {pair.b}"
            if area_a:
                d = np.abs(ca - cb)
                assert np.all(d <= CENTROID_TOLERANCE), f"{name}: centroids {ca.round(2)} vs {cb.round(2)} ({d} px)"

    @needs_images
    def test_goal_images_place_unhidden_objects_alike(self, pair):
        """The goal images as rendered (arm in the goal posture): objects the arm hides in neither agree."""
        compared = 0
        for goal in goal_suite():
            (fa, hidden_a), (fb, hidden_b) = hidden_by_arm(pair.sim_a, goal), hidden_by_arm(pair.sim_b, goal)
            for name in set(NAMES) - hidden_a - hidden_b:
                (ca, _), (cb, _) = centroid(fa, name), centroid(fb, name)
                compared += 1
                assert np.all(np.abs(ca - cb) <= CENTROID_TOLERANCE), f"{goal.name}/{name}: {ca} vs {cb}"
        total = len(goal_suite()) * len(NAMES)
        assert compared >= 0.8 * total, f"only {compared} of {total} objects were unhidden in both"

    @needs_images
    def test_goal_images_hide_the_same_objects(self, pair):
        """The arm's shape decides what it hides in a goal image; a simulator with other link shapes differs."""
        for goal in goal_suite():
            hidden_a, hidden_b = hidden_by_arm(pair.sim_a, goal)[1], hidden_by_arm(pair.sim_b, goal)[1]
            assert hidden_a == hidden_b, f"{goal.name}: the arm hides {hidden_a} in {pair.a}, {hidden_b} in {pair.b}"

    @needs_images
    def test_depth_agrees_on_object_surfaces(self, pair):
        """Lifted to 3D with each simulator's own camera, each object's visible surface is in the same place.

        Raw depth is not compared pixel by pixel: renderers may sample half a
        pixel apart, which moves a grazing surface's depth by several mm. The
        mean surface points must agree within one pixel's footprint (about 13 mm
        at 64x64 and 0.9 m).
        """
        for goal in LAYOUTS:
            fa, fb = render(pair.sim_a, goal, parked=True), render(pair.sim_b, goal, parked=True)
            for name in NAMES:
                pa, pb = object_points(fa, name), object_points(fb, name)
                d = np.linalg.norm(pa.mean(axis=0) - pb.mean(axis=0))
                footprint = float(np.median(fa.depth[fa.mask(name)])) / fa.camera.K[1, 1]  # metres per pixel
                assert d < footprint, (
                    f"{layout_id(goal)}/{name}: surfaces {d * 1000:.1f} mm apart (1 px = {footprint * 1000:.1f} mm)"
                )

    @needs_images
    def test_cube_colours_agree(self, pair):
        """Each cube's pixels are dominated by its own colour channel in both renderers."""
        channel = {"red": 0, "green": 1, "blue": 2}
        for name, sim in pair:
            frame = render(sim, None, parked=True)
            for cube in DEFAULT_SCENE.cubes:
                mean = frame.rgb[frame.mask(cube.name)].astype(float).mean(axis=0)  # (3,)
                assert int(np.argmax(mean)) == channel[cube.colour], f"{cube.name} looks {mean.round()} in {name}"

    # ---------------------------------------------------------------- dynamics, by outcome
    def test_scripted_pick_and_place_ends_alike(self, pair):
        for name in ("place_blue_left_box_over", "place_green_right_box_home"):
            goal = get_goal(name)
            a, b = (attempt(e, goal) for e in pair_envs(pair))
            assert a.success and b.success, f"{name}: {pair.a}={a.success}, {pair.b}={b.success}"
            pa, pb = a.final_state.position(goal.object), b.final_state.position(goal.object)
            assert np.linalg.norm(pa - pb) < 0.03, f"{name}: the cube rests {np.linalg.norm(pa - pb):.3f} m apart"
            assert abs(pa[2] - pb[2]) < 0.005, "both cubes rest on the box floor"

    def test_scripted_pushes_succeed_in_both(self, pair):
        envs = pair_envs(pair)
        for name in PUSHES:
            outcomes = [attempt(e, get_goal(name)).success for e in envs]
            assert outcomes == [True, True], f"{name}: {pair.a}={outcomes[0]}, {pair.b}={outcomes[1]}"

    def test_pushed_cubes_end_within_3_cm(self, pair):
        """After the pusher stops, the cube slides on by an amount the contact and friction models decide."""
        envs = pair_envs(pair)
        for name in PUSHES:
            goal = get_goal(name)
            pa, pb = (attempt(e, goal).final_state.position(goal.object) for e in envs)
            assert np.linalg.norm(pa - pb) < 0.03, f"{name}: pushed cubes {np.linalg.norm(pa - pb):.3f} m apart"

    def test_blind_posture_moves_solve_the_same_goals(self, pair):
        """Which reaching and pushing goals the arm's posture alone solves (``poel goals blind``) is the task's,
        not the engine's: a backend whose sweeps solve other goals scores learners differently."""
        envs = pair_envs(pair)
        for goal in goal_suite():
            if goal.category not in ("reaching", "pushing"):
                continue
            a, b = (blind_attempt(e, goal) for e in envs)
            assert a.success == b.success, (
                f"{goal.name}: the blind move succeeds on {pair.a}={a.success}, {pair.b}={b.success}")
            assert abs(a.cube_moved_m - b.cube_moved_m) < 0.05, (
                f"{goal.name}: the blind move moves the cube {a.cube_moved_m:.3f} m on {pair.a}, "
                f"{b.cube_moved_m:.3f} m on {pair.b}")

    def test_open_loop_actions_move_the_arm_alike(self, pair):
        """The same 30 random actions: the measured joints never drift more than 0.1 rad apart."""
        actions = np.random.default_rng(0).uniform(-1, 1, (30, 5)).astype(np.float32)
        traces = []
        for env in pair_envs(pair):
            env.reset(seed=0)
            traces.append(np.array([env.step(a)[4]["state"]["joints"] for a in actions]))  # (30, 7)
        worst = np.abs(traces[0] - traces[1]).max()
        assert worst < 0.1, f"joints drift {worst:.3f} rad apart under the same actions"

    def test_held_cube_closures_agree_within_a_tenth(self, pair):
        """The closure at which a 5 cm cube stops the jaws depends on the jaws' shape and joints."""
        closures = [hold_cube(sim, "blue_cube") for _, sim in pair]
        assert abs(closures[0] - closures[1]) < 0.1, f"closures {closures}"

    @pytest.mark.parametrize("box", [b.name for b in DEFAULT_SCENE.boxes])
    def test_dropped_cube_rests_on_the_box_floor(self, pair, box):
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

    # ---------------------------------------------------------------- the gymnasium env
    @pytest.mark.parametrize("obs_mode", ["pixels", "state"])
    def test_same_spaces_and_info(self, pair, obs_mode):
        envs = pair_envs(pair, obs_mode)
        assert envs[0].action_space == envs[1].action_space
        assert envs[0].observation_space == envs[1].observation_space
        (oa, ia), (ob, ib) = (e.reset(seed=0) for e in envs)
        assert oa.keys() == ob.keys() and set(ia) == set(ib)
        assert ia["labels"] == ib["labels"]
        assert set(ia["object_positions"]) == set(ib["object_positions"])
        assert np.allclose(oa["proprio"], ob["proprio"], atol=1e-3)
        step_a, step_b = (e.step(np.zeros(5, dtype=np.float32)) for e in envs)
        assert set(step_a[4]) == set(step_b[4]) and step_a[1:4] == step_b[1:4]

    @pytest.mark.parametrize("obj", ["red_cube", "green_cube", "blue_cube"])
    def test_near_object_starts_agree(self, pair, obj):
        """The near start is drawn by the env from the seed, so both simulators start in the same pose."""
        envs = pair_envs(pair)
        (_, ia), (_, ib) = (e.reset(seed=11, options={"init": "near", "object": obj}) for e in envs)
        assert np.allclose(ia["state"]["joints"], ib["state"]["joints"], atol=1e-6)
        assert np.allclose(ia["ee_position"], ib["ee_position"], atol=0.01)
        assert ia["labels"][obj]["proximity"] and ib["labels"][obj]["proximity"]
