"""The shipped checkpoint: conformance, agreement with the oracle, boxes in the caller's pixels."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from poel_detector_oracle import OracleDetector
from poel_detector_yolo.dataset import sample_scenes
from poel_detector_yolo.yolo import DEFAULT_WEIGHTS, YoloDetector

from poel_core.errors import ConfigError
from poel_core.registry import create, get_registry
from poel_core.testing import DetectorConformance

CLEARLY_VISIBLE = 40  # pixels at 160 x 160


@pytest.fixture(scope="module")
def detector():
    return YoloDetector()


class TestYoloConformance(DetectorConformance):
    capabilities = {"3d"}

    @pytest.fixture
    def simulator(self, pybullet):
        return pybullet


def test_shipped_checkpoint_is_small_and_registered():
    assert DEFAULT_WEIGHTS.exists() and DEFAULT_WEIGHTS.stat().st_size < 10e6
    backend = get_registry().get("detector", "yolo")
    assert "3d" in backend.capabilities


def test_matches_the_oracle_on_fixed_scenes(detector, pybullet):
    """Labels of the clearly visible objects and their 3D positions agree with ground truth."""
    oracle = OracleDetector(min_pixels=CLEARLY_VISIBLE)
    faint = OracleDetector(min_pixels=1)
    for sample in sample_scenes(pybullet, 6, seed=4242, size=160, jitter=None, depth=True):
        clear = {d.label: d for d in oracle.detect(sample.frame, simulator=pybullet)}
        present = {d.label for d in faint.detect(sample.frame, simulator=pybullet)}
        ours = {d.label: d for d in detector.detect(sample.frame, simulator=pybullet)}
        assert set(clear) <= set(ours) <= present, (sample.situations, sorted(clear), sorted(ours))
        for label, truth in clear.items():
            err = np.linalg.norm(np.array(ours[label].position) - np.array(truth.position))
            assert err < 0.04, f"{label} ({sample.situations.get(label, 'static')}) is {err:.3f} m off"


def test_boxes_are_in_the_given_frame_pixels(detector, pybullet):
    """On the 64 px camera frame the detector renders its own larger frame but answers in 64 px."""
    pybullet.reset(seed=0)
    frame = pybullet.render(depth=True)
    assert frame.rgb.shape[:2] == (64, 64) and detector.render_size > 64
    truth = {d.label: d.box for d in OracleDetector().detect(frame, simulator=pybullet)}
    for d in detector.detect(frame, simulator=pybullet):
        assert all(0 <= c <= 64 for c in d.box)
        cx, cy = (d.box[0] + d.box[2]) / 2, (d.box[1] + d.box[3]) / 2
        tx, ty = (truth[d.label][0] + truth[d.label][2]) / 2, (truth[d.label][1] + truth[d.label][3]) / 2
        assert abs(cx - tx) < 1.5 and abs(cy - ty) < 1.5, (d.label, d.box, truth[d.label])


def test_without_the_simulator_it_runs_on_the_frame(detector, pybullet):
    pybullet.reset(seed=0)
    frame = pybullet.render(160, 160, depth=True)
    labels = {d.label for d in detector.detect(frame)}
    assert {c.name for c in pybullet.scene.cubes} <= labels


def test_missing_weights_is_a_user_error(tmp_path):
    with pytest.raises(ConfigError, match="no YOLO checkpoint"):
        create("detector", "yolo", weights=str(tmp_path / "none.pt"))


def test_core_never_imports_ultralytics():
    code = (
        "import sys; from poel_core.registry import get_registry; r = get_registry();"
        "r.create('detector', 'oracle'); import poel_detector_yolo, poel_detector_yolo.plugin;"
        "print('ultralytics' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False", out.stderr


def test_detection_leaves_torch_threads_alone(detector, pybullet):
    """ultralytics sets torch's threads to cores - 1 on first use; the agent sharing the process keeps its own."""
    import torch

    before = torch.get_num_threads()
    pybullet.reset(seed=0)
    detector.detect(pybullet.render(depth=True), simulator=pybullet)
    assert torch.get_num_threads() == before


def test_finds_a_cube_inside_a_tray(detector, pybullet):
    """The nested case: a cube lying in each tray is reported with its position."""
    pybullet.reset(seed=0)
    for cube, tray in (("green_cube", "right_box"), ("red_cube", "left_box")):
        spec = pybullet.scene.box(tray)
        pybullet.set_object_pose(cube, [spec.position[0], spec.position[1], 0.035], [0.0, 0.0, 0.0, 1.0])
    frame = pybullet.render(160, 160, depth=True)
    found = {d.label: d for d in detector.detect(frame, simulator=pybullet)}
    state = pybullet.get_state()
    for cube in ("green_cube", "red_cube"):
        assert cube in found, sorted(found)
        assert np.linalg.norm(np.array(found[cube].position) - state.position(cube)) < 0.04
    off = YoloDetector(tray_search=False)
    assert off.tray_search is False


@pytest.mark.parametrize("first", ["sim", "detector"])
def test_mujoco_and_yolo_in_one_process(first):
    """MuJoCo's EGL and triton's LLVM crash a process if triton loads second; either creation order works."""
    make = {"sim": "s = create('simulator', 'mujoco'); s.reset(seed=0)", "detector": "d = create('detector', 'yolo')"}
    then = make["detector" if first == "sim" else "sim"]
    code = (
        "from poel_core.registry import create\n"
        f"{make[first]}\n{then}\n"
        "print(sorted(x.label for x in d.detect(s.render(depth=True), simulator=s)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "red_cube" in out.stdout
