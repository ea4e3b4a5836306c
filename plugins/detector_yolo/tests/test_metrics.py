"""Average precision and error summaries on hand-made cases with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from poel_detector_yolo.metrics import DetectionScore, average_precision, error_summary, iou

from poel_core.records import Detection


def det(label, box, score=0.9):
    return Detection(label, tuple(float(c) for c in box), score)


def test_iou():
    assert iou((0, 0, 2, 2), (0, 0, 2, 2)) == 1.0
    assert iou((0, 0, 2, 2), (1, 0, 3, 2)) == pytest.approx(1 / 3)
    assert iou((0, 0, 1, 1), (2, 2, 3, 3)) == 0.0


def test_perfect_detector_scores_one():
    score = DetectionScore(["a", "b"])
    for k in range(5):
        truth = {"a": (k, 0, k + 4, 4), "b": (10, 10, 14, 15)}
        score.add(truth, [det(n, b) for n, b in truth.items()])
    for c in score.per_class().values():
        assert c["mAP50"] == pytest.approx(1.0) and c["mAP50-95"] == pytest.approx(1.0)
        assert c["instances"] == 5


def test_half_found_and_ranked_false_positive():
    """Two of four objects found, one confident false positive ranked first."""
    score = DetectionScore(["a"])
    score.add({"a": (0, 0, 10, 10)}, [det("a", (50, 50, 60, 60), 0.99), det("a", (0, 0, 10, 10), 0.9)])
    score.add({"a": (0, 0, 10, 10)}, [det("a", (1, 0, 11, 10), 0.8)])  # IoU 0.82: a hit at 0.5, not at 0.85
    score.add({"a": (0, 0, 10, 10)}, [])
    score.add({"a": (0, 0, 10, 10)}, [])
    c = score.per_class()["a"]
    # ranked: FP, TP, TP -> precision 0, 1/2, 2/3 at recall 0, 1/4, 1/2; envelope 2/3 up to recall 1/2
    expect50 = (51 * (2 / 3)) / 101  # recall points 0.00 ... 0.50 have precision 2/3, the rest 0
    assert c["mAP50"] == pytest.approx(expect50, abs=1e-9)
    assert c["mAP50-95"] < c["mAP50"]


def test_ignored_labels_are_not_false_positives():
    score = DetectionScore(["a"])
    score.add({}, [det("a", (0, 0, 3, 3))], ignore={"a"})
    score.add({"a": (0, 0, 5, 5)}, [det("a", (0, 0, 5, 5))])
    assert score.per_class()["a"]["mAP50"] == pytest.approx(1.0)


def test_class_without_truth_is_nan():
    score = DetectionScore(["a", "b"])
    score.add({"a": (0, 0, 5, 5)}, [det("a", (0, 0, 5, 5))])
    assert math.isnan(score.per_class()["b"]["mAP50"])


def test_average_precision_envelope():
    assert average_precision(np.array([0.5, 1.0]), np.array([1.0, 1.0])) == pytest.approx(1.0)
    assert average_precision(np.array([0.5]), np.array([0.5])) == pytest.approx(51 * 0.5 / 101)
    assert average_precision(np.array([]), np.array([])) == 0.0


def test_error_summary():
    s = error_summary([0.01, 0.02, 0.03, 0.04])
    assert s["n"] == 4 and s["median_m"] == pytest.approx(0.025) and s["p95_m"] == pytest.approx(0.0385)
    assert error_summary([])["median_m"] is None
