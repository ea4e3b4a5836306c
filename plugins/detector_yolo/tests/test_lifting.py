"""3D lifting on exact synthetic frames: depth path, colour test, table-plane fallback, trays."""

from __future__ import annotations

import numpy as np
import pytest
from poel_detector_oracle import mask_box
from poel_detector_yolo.lifting import camera_centre, lift, pixel_ray, ray_plane
from poel_detector_yolo.synthetic import camera, render
from poel_task_tabletop.scene import DEFAULT_SCENE

RED = tuple(int(255 * c) for c in DEFAULT_SCENE.cube("red_cube").rgba[:3])
HALF = np.full(3, 0.025)


def test_camera_geometry():
    cam = camera()
    assert np.allclose(camera_centre(cam), DEFAULT_SCENE.camera.eye)
    centre = (cam.width - 1) / 2
    ray = pixel_ray(cam, centre, centre)
    look = np.subtract(DEFAULT_SCENE.camera.target, DEFAULT_SCENE.camera.eye)
    assert np.allclose(ray, look / np.linalg.norm(look))
    assert np.allclose(ray_plane(cam, centre, centre, 0.0), DEFAULT_SCENE.camera.target, atol=1e-9)
    assert ray_plane(cam, centre, -5000.0, 0.0) is None  # a ray above the horizon never meets the table


@pytest.mark.parametrize("centre", [(0.68, 0.0, 0.025), (0.45, 0.25, 0.025), (0.55, -0.2, 0.2), (0.35, 0.1, 0.12)])
def test_depth_lifting_of_a_cube(centre):
    frame = render(camera(), [("red_cube", np.array(centre), HALF, RED)])
    box = mask_box(frame.mask("red_cube"))
    p = lift("red_cube", box, frame.camera, frame.depth, DEFAULT_SCENE, frame.rgb)
    assert np.linalg.norm(np.array(p) - centre) < 0.012, p


def test_colour_test_ignores_an_occluder():
    """A grey finger right in front of the cube's middle: colour-gated depth still finds the cube."""
    centre = np.array([0.55, 0.0, 0.1])
    finger = ("finger", centre + np.array([0.033, 0.0, 0.038]), np.array([0.004, 0.012, 0.012]), (90, 90, 90))
    frame = render(camera(), [("red_cube", centre, HALF, RED), finger])
    box = mask_box(frame.mask("red_cube"))
    gated = lift("red_cube", box, frame.camera, frame.depth, DEFAULT_SCENE, frame.rgb)
    plain = lift("red_cube", box, frame.camera, frame.depth, DEFAULT_SCENE)
    assert np.linalg.norm(np.array(gated) - centre) < 0.015
    assert np.linalg.norm(np.array(gated) - centre) < np.linalg.norm(np.array(plain) - centre)


def test_table_plane_without_depth():
    centre = np.array([0.6, 0.12, 0.025])
    frame = render(camera(), [("blue_cube", centre, HALF, (20, 50, 220))])
    p = lift("blue_cube", mask_box(frame.mask("blue_cube")), frame.camera)
    assert np.linalg.norm(np.array(p) - centre) < 0.015
    assert abs(p[2] - 0.025) < 1e-9  # on the plane through a resting cube's centre


def test_tray_is_its_floor_centre():
    spec = DEFAULT_SCENE.box("left_box")
    half = np.array([spec.inner[0] / 2 + spec.wall_thickness, spec.inner[1] / 2 + spec.wall_thickness,
                     spec.wall_height / 2])
    centre = np.array([spec.position[0], spec.position[1], spec.wall_height / 2])
    frame = render(camera(), [("left_box", centre, half, (140, 100, 60))])
    p = lift("left_box", mask_box(frame.mask("left_box")), frame.camera, frame.depth)
    assert p[2] == 0.0
    assert np.linalg.norm(np.array(p[:2]) - spec.position[:2]) < 0.015


def test_box_in_a_larger_depth_frame_scales():
    """The 64 px camera's box and a 160 px depth: lifting uses the depth's own pixels."""
    centre = np.array([0.6, -0.1, 0.025])
    big = render(camera(size=160), [("red_cube", centre, HALF, RED)])
    box = mask_box(big.mask("red_cube"))
    p = lift("red_cube", box, big.camera, big.depth, DEFAULT_SCENE, big.rgb)
    assert np.linalg.norm(np.array(p) - centre) < 0.012
