"""The colour search inside trays, on exact synthetic frames."""

from __future__ import annotations

import numpy as np
from poel_detector_oracle import mask_box
from poel_detector_yolo.synthetic import camera, render
from poel_detector_yolo.tray_search import colour_mask, search_trays
from poel_task_tabletop.scene import DEFAULT_SCENE

COLOURS = {c.name: c.rgba[:3] for c in DEFAULT_SCENE.cubes}


def tray_frame(cube: str | None):
    spec = DEFAULT_SCENE.box("right_box")
    half = np.array([spec.inner[0] / 2 + spec.wall_thickness, spec.inner[1] / 2 + spec.wall_thickness, 0.005])
    floor = ("right_box", np.array([*spec.position[:2], 0.005]), half, (128, 128, 128))
    boxes = [floor]
    if cube:
        rgb = tuple(int(255 * v) for v in DEFAULT_SCENE.cube(cube).rgba[:3])
        centre = np.array([spec.position[0] + 0.02, spec.position[1] - 0.01, 0.035])
        boxes.append((cube, centre, np.full(3, 0.025), rgb))
    return render(camera(), boxes)


def test_finds_the_cube_in_the_tray_with_its_mask_box():
    frame = tray_frame("green_cube")
    tray = mask_box(frame.mask("right_box") | frame.mask("green_cube"))
    found = search_trays(frame.rgb, [tray], COLOURS)
    assert found == {"green_cube": mask_box(frame.mask("green_cube"))}


def test_empty_tray_and_other_places_give_nothing():
    frame = tray_frame(None)
    assert search_trays(frame.rgb, [mask_box(frame.mask("right_box"))], COLOURS) == {}
    full = tray_frame("red_cube")
    assert search_trays(full.rgb, [(0.0, 0.0, 20.0, 20.0)], COLOURS) == {}  # a box away from the cube


def test_colour_mask_ignores_dark_and_grey_pixels():
    rgb = np.array([[[200, 30, 30], [10, 1, 1], [120, 120, 120], [150, 90, 50]]], np.uint8)
    assert colour_mask(rgb, COLOURS["red_cube"]).tolist() == [[True, False, False, False]]
