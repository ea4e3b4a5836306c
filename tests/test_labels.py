"""Batch purpose labels (from detector positions) at and around the thresholds."""

from __future__ import annotations

import numpy as np
import pytest
from poel_task_tabletop import labels
from poel_task_tabletop import thresholds as T

from poel_core.records import Detection

EPS = 1e-6


@pytest.mark.parametrize("delta,expected", [(-EPS, True), (0.0, True), (EPS, False)])
def test_proximity_batch(delta, expected):
    objects = np.array([[[0.5, 0.0, 0.025], [0.0, 0.5, 0.025]]])  # (1, 2, 3)
    ee = objects[:, 0] + np.array([0.0, T.PROXIMITY_RADIUS + delta, 0.0])  # (1, 3)
    got = labels.proximity(ee, objects)
    assert got.shape == (1, 2) and got[0, 0] == expected and not got[0, 1]


@pytest.mark.parametrize("delta,expected", [(-EPS, False), (0.0, True), (EPS, True)])
def test_lifting_batch(delta, expected):
    z0 = np.array([0.025, 0.025])
    objects = np.array([[[0.5, 0.0, 0.025 + T.LIFT_HEIGHT + delta], [0.0, 0.5, 0.025]]])
    got = labels.lifting(objects, z0)
    assert got.tolist() == [[expected, False]]


def test_batch_shapes_broadcast_over_time():
    ee = np.zeros((4, 6, 3))  # (T, B, 3)
    objects = np.zeros((4, 6, 3, 3))  # (T, B, K, 3)
    assert labels.proximity(ee, objects).shape == (4, 6, 3)
    assert labels.lifting(objects, np.zeros(3)).shape == (4, 6, 3)
    assert labels.displacement(objects, np.ones((3, 3))).shape == (4, 6, 3)


def test_detection_to_scene_object():
    from poel_task_tabletop.scene import DEFAULT_SCENE

    scene = DEFAULT_SCENE.objects  # the caller passes the scene: a record consults none
    blue = Detection("blue_cube", (0, 0, 4, 4), 0.9).as_scene_object(scene)
    assert (blue.colour, blue.kind) == ("blue", "cube") and blue.size[0] == pytest.approx(0.05)
    ball = Detection("yellow_ball", (0, 0, 4, 4), 0.9).as_scene_object(scene)
    assert (ball.colour, ball.kind) == ("yellow", "ball")
    box = Detection("left_box", (0, 0, 4, 4), 0.9).as_scene_object(scene)
    assert (box.kind, box.colour) == ("box", "brown")
    bare = Detection("left_box", (0, 0, 4, 4), 0.9).as_scene_object()  # no scene: from the label alone
    assert (bare.kind, bare.colour, bare.size) == ("box", "left", (0.0, 0.0, 0.0))


def test_records_do_not_import_the_scene():
    """records.py is below scene.py: scene imports records, never the other way (no import cycle)."""
    import ast
    import inspect

    import poel_core.records as records

    tree = ast.parse(inspect.getsource(records))
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert not {m for m in imported if m.endswith("scene")}
