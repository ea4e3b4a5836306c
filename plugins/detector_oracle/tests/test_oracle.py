"""The oracle detector: boxes are the segmentation's, positions the simulator's, on real simulators."""

from __future__ import annotations

import numpy as np
import pytest
from poel_detector_oracle import OracleDetector, ground_truth_positions, mask_box, segmentation_boxes

from poel_core.errors import ConfigError
from poel_core.records import CameraParams, Frame
from poel_core.registry import create, get_registry
from poel_core.testing import DetectorConformance, check_detector


@pytest.fixture(scope="module", params=["pybullet", "mujoco"])
def simulator(request):
    sim = create("simulator", request.param)
    yield sim
    sim.close()


@pytest.fixture
def detector():
    return OracleDetector()


class TestOracleConformance(DetectorConformance):
    capabilities = {"3d"}


def test_registered():
    backend = get_registry().get("detector", "oracle")
    assert "3d" in backend.capabilities
    assert isinstance(create("detector", "oracle"), OracleDetector)


def test_mask_box_edges():
    mask = np.zeros((8, 10), bool)
    mask[0, 0] = True
    assert mask_box(mask) == (0.0, 0.0, 1.0, 1.0)
    mask[5, 7] = True
    assert mask_box(mask) == (0.0, 0.0, 8.0, 6.0)
    assert mask_box(mask, min_pixels=3) is None
    assert mask_box(np.zeros((4, 4), bool)) is None


def _frame(seg: np.ndarray, ids: dict[int, str]) -> Frame:
    cam = CameraParams(seg.shape[1], seg.shape[0], np.eye(3), np.eye(4))
    return Frame(np.zeros((*seg.shape, 3), np.uint8), cam, None, seg, ids)


def test_segmentation_boxes_merge_ids_and_drop_faint():
    seg = -np.ones((20, 20), np.int32)
    seg[2:5, 3:9] = 0  # two link ids of one object
    seg[6:8, 3:4] = 7
    seg[15, 15] = 1  # a one-pixel sliver
    boxes = segmentation_boxes(_frame(seg, {0: "red_cube", 7: "red_cube", 1: "blue_cube"}),
                               ["red_cube", "blue_cube", "green_cube"], min_pixels=2)
    assert boxes == {"red_cube": (3.0, 2.0, 9.0, 8.0)}


def test_without_simulator_needs_segmentation():
    seg = -np.ones((8, 8), np.int32)
    seg[1:3, 1:3] = 0
    dets = OracleDetector().detect(_frame(seg, {0: "red_cube"}))
    assert [(d.label, d.box, d.position) for d in dets] == [("red_cube", (1.0, 1.0, 3.0, 3.0), None)]
    frame = _frame(seg, {0: "red_cube"})
    frame.segmentation = None
    with pytest.raises(ConfigError, match="segmentation"):
        OracleDetector().detect(frame)
    with pytest.raises(ConfigError):
        OracleDetector(min_pixels=0)


def test_follows_a_moved_cube(simulator):
    """Teleport a cube: the box moves to its new projection and the position is the state's."""
    simulator.reset(seed=0)
    target = np.array([0.62, -0.28, 0.025])
    simulator.set_object_pose("red_cube", target, [0.0, 0.0, 0.0, 1.0])
    frame = simulator.render(160, 160)  # no segmentation: the oracle renders its own
    dets = {d.label: d for d in OracleDetector().detect(frame, simulator=simulator)}
    assert set(dets) == {o.name for o in simulator.scene.objects}
    red = dets["red_cube"]
    assert np.allclose(red.position, simulator.get_state().position("red_cube"), atol=1e-6)
    assert np.linalg.norm(np.array(red.position) - target) < 0.01
    u, v, _ = frame.camera.project(target[None])[0]
    x0, y0, x1, y1 = red.box
    assert x0 - 1 <= u <= x1 and y0 - 1 <= v <= y1, f"box {red.box} does not contain the projection ({u}, {v})"
    assert (red.colour, red.kind, red.score) == ("red", "cube", 1.0)


def test_box_positions_are_the_scene_floor_centres(simulator):
    simulator.reset(seed=0)
    truth = ground_truth_positions(simulator.scene, simulator)
    for box in simulator.scene.boxes:
        assert np.allclose(truth[box.name][:2], box.position[:2], atol=0.01)


def test_hidden_cube_is_not_reported(simulator):
    """A cube moved off camera is not detected; the check function then complains."""
    simulator.reset(seed=0)
    simulator.set_object_pose("green_cube", [0.5, 2.5, 0.025], [0.0, 0.0, 0.0, 1.0])
    frame = simulator.render(depth=True, segmentation=True)
    labels = {d.label for d in OracleDetector().detect(frame, simulator=simulator)}
    assert "green_cube" not in labels and "red_cube" in labels
    simulator.reset(seed=0)
    check_detector(OracleDetector(), simulator, {"3d"})
