"""Rendering: the same state puts every object in the same place in every simulator's image.

Each state is a goal's target layout. With the arm parked behind the robot
base nothing hides the objects, so every object's segmentation centroid
must agree within 2 px at 64x64. With the arm in the goal posture (the goal
images themselves), the arm's shape decides what it hides, and that is a
known difference between simulators (see the xfail below).
"""

from __future__ import annotations

import numpy as np
import pytest

from poel_core.goals import goal_suite
from poel_core.scene import DEFAULT_SCENE

CENTROID_TOLERANCE = 2.0  # px at 64x64
PARKED_JOINT0 = 2.9  # rad: the arm turned to face away from the camera
HIDDEN_FRACTION = 0.1  # an object with 10% fewer pixels than with the arm parked is hidden by the arm
NAMES = [o.name for o in DEFAULT_SCENE.objects]
pytestmark = pytest.mark.needs("depth", "segmentation")
LAYOUTS = [None, *goal_suite()]  # None: the reset scene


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


@pytest.mark.parametrize("goal", LAYOUTS, ids=layout_id)
def test_cube_masks_match_the_camera_projection(sim, goal):
    frame = render(sim, goal, parked=True)
    state = sim.get_state()
    for cube in DEFAULT_SCENE.cubes:
        c, area = centroid(frame, cube.name)
        assert area > 0, f"{cube.name} is not visible"
        uv = frame.camera.project(state.position(cube.name)[None])[0, :2]
        assert np.all(np.abs(c - uv) < 3.0), f"{cube.name}: centroid {c.round(1)} vs projection {uv.round(1)}"


@pytest.mark.parametrize("goal", LAYOUTS, ids=layout_id)
def test_unoccluded_objects_are_in_the_same_place(pair, goal):
    fa, fb = render(pair.sim_a, goal, parked=True), render(pair.sim_b, goal, parked=True)
    for name in NAMES:
        (ca, area_a), (cb, area_b) = centroid(fa, name), centroid(fb, name)
        assert (area_a > 0) == (area_b > 0), f"{name}: visible in only one of {pair.a}, {pair.b}"
        if area_a:
            d = np.abs(ca - cb)
            assert np.all(d <= CENTROID_TOLERANCE), f"{name}: centroids {ca.round(2)} vs {cb.round(2)} ({d} px)"


def hidden_by_arm(sim, goal) -> tuple[object, set[str]]:
    """The goal image's frame and the objects the arm hides (>10% fewer pixels than with the arm parked)."""
    parked, frame = render(sim, goal, parked=True), render(sim, goal, parked=False)
    hidden = {n for n in NAMES if centroid(frame, n)[1] < (1 - HIDDEN_FRACTION) * centroid(parked, n)[1]}
    return frame, hidden


def test_goal_images_place_unhidden_objects_alike(pair):
    """The goal images as rendered (arm in the goal posture): objects the arm hides in neither agree within 2 px."""
    compared = 0
    for goal in goal_suite():
        (fa, hidden_a), (fb, hidden_b) = hidden_by_arm(pair.sim_a, goal), hidden_by_arm(pair.sim_b, goal)
        for name in set(NAMES) - hidden_a - hidden_b:
            (ca, _), (cb, _) = centroid(fa, name), centroid(fb, name)
            compared += 1
            assert np.all(np.abs(ca - cb) <= CENTROID_TOLERANCE), f"{goal.name}/{name}: {ca} vs {cb}"
    total = len(goal_suite()) * len(NAMES)
    assert compared >= 0.8 * total, f"only {compared} of {total} objects were unhidden in both"


@pytest.mark.xfail(
    reason="known difference: the arm's link shapes differ (capsules in MuJoCo, the URDF meshes in PyBullet), "
    "so in some goal images the arm hides different objects",
    strict=False,
)
def test_goal_images_hide_the_same_objects(pair):
    for goal in goal_suite():
        hidden_a, hidden_b = hidden_by_arm(pair.sim_a, goal)[1], hidden_by_arm(pair.sim_b, goal)[1]
        assert hidden_a == hidden_b, f"{goal.name}: the arm hides {hidden_a} in {pair.a}, {hidden_b} in {pair.b}"


def object_points(frame, name: str) -> np.ndarray:
    """World points (N, 3) of an object's pixels, lifted with the frame's own depth and camera."""
    ys, xs = np.nonzero(frame.mask(name))
    return np.array([frame.camera.unproject(u, v, frame.depth[v, u]) for u, v in zip(xs, ys, strict=True)])


def test_depth_lifts_cube_pixels_onto_the_cube(sim):
    frame = render(sim, None, parked=True)
    for cube in DEFAULT_SCENE.cubes:
        c, s = np.cos(cube.yaw), np.sin(cube.yaw)
        local = (object_points(frame, cube.name) - cube.position) @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        assert np.all(np.abs(local) <= cube.size / 2 + 0.003), f"{cube.name}: depth pixels off the cube"
        assert np.all(np.abs(local).max(axis=1) >= cube.size / 2 - 0.003), f"{cube.name}: depth inside the cube"


def test_depth_agrees_on_object_surfaces(pair):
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


def test_cube_colours_agree(pair):
    """Each cube's pixels are dominated by its own colour channel in both renderers."""
    channel = {"red": 0, "green": 1, "blue": 2}
    for _, sim in pair:
        frame = render(sim, None, parked=True)
        for cube in DEFAULT_SCENE.cubes:
            mean = frame.rgb[frame.mask(cube.name)].astype(float).mean(axis=0)  # (3,)
            assert int(np.argmax(mean)) == channel[cube.colour], f"{cube.name} looks {mean.round()} in {sim}"
