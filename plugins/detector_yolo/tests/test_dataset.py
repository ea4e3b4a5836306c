"""The dataset writer on a real simulator: files, label format, boxes equal to the oracle's."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image
from poel_detector_oracle import OracleDetector
from poel_detector_yolo.dataset import class_names, min_pixels, sample_scenes, write_dataset
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import ConfigError


def test_writes_yolo_layout(tmp_path, lend):
    meta = write_dataset(["pybullet"], 6, tmp_path, size=96, make_simulator=lend)
    names = class_names(DEFAULT_SCENE)
    assert meta["split"] == {"val": 1, "train": 5} and meta["names"] == names
    yaml = (tmp_path / "data.yaml").read_text()
    assert f"path: {tmp_path.resolve()}" in yaml and "  4: right_box" in yaml
    total = 0
    for split in ("train", "val"):
        for png in (tmp_path / "images" / split).glob("*.png"):
            assert Image.open(png).size == (96, 96)
            lines = (tmp_path / "labels" / split / f"{png.stem}.txt").read_text().splitlines()
            for line in lines:
                cls, *xywh = line.split()
                assert 0 <= int(cls) < len(names)
                assert all(0.0 < float(v) <= 1.0 for v in xywh), line
            total += len(lines)
    assert total == sum(meta["labels_per_class"].values()) >= 6 * 3  # at least the cubes, nearly always
    assert json.loads((tmp_path / "meta.json").read_text())["size"] == 96


def test_labels_are_the_oracle_boxes(pybullet):
    """Without jitter, the writer's boxes are exactly what the oracle reports for the same scene."""
    oracle = OracleDetector(min_pixels=min_pixels(128, 128))
    for sample in sample_scenes(pybullet, 4, seed=5, size=128, jitter=None):
        dets = {d.label: d.box for d in oracle.detect(sample.frame, simulator=pybullet)}
        assert dets == sample.boxes


def test_reproducible_and_streams_differ(pybullet):
    a = [s.state.to_dict() for s in sample_scenes(pybullet, 2, seed=1, size=64)]
    b = [s.state.to_dict() for s in sample_scenes(pybullet, 2, seed=1, size=64)]
    c = [s.state.to_dict() for s in sample_scenes(pybullet, 2, seed=1, size=64, stream=1)]
    assert a == b and a != c
    frames = [s.frame.rgb for s in sample_scenes(pybullet, 3, seed=2, size=64)]
    assert not np.array_equal(frames[0], frames[1])


def test_user_errors(tmp_path):
    with pytest.raises(ConfigError, match="at least 2"):
        write_dataset(["pybullet"], 1, tmp_path)
    with pytest.raises(ConfigError, match="no simulator"):
        write_dataset([], 5, tmp_path)
