"""Detection metrics: COCO-style average precision per class, and 3D errors.

Implemented here in numpy (not taken from ultralytics) so the same numbers
score every detector, the oracle included.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

IOU_THRESHOLDS = np.round(np.arange(0.5, 0.96, 0.05), 2)  # (10,)


def iou(a: Sequence[float], b: Sequence[float]) -> float:
    """Intersection over union of two (x0, y0, x1, y1) boxes."""
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def average_precision(recall: np.ndarray, precision: np.ndarray) -> float:
    """Mean over 101 recall levels of the best precision at that recall or more (as pycocotools).

    ``recall`` and ``precision`` are cumulative, in descending score order.
    """
    r = np.asarray(recall, dtype=float)
    p = np.flip(np.maximum.accumulate(np.flip(np.asarray(precision, dtype=float))))  # monotone envelope
    idx = np.searchsorted(r, np.linspace(0, 1, 101), side="left")  # first point reaching each level
    ok = idx < len(r)
    return float(np.sum(p[idx[ok]]) / 101)


@dataclass
class ClassRecord:
    """Every prediction of one class (score, image, box) and the ground truth per image."""

    predictions: list[tuple[float, int, tuple[float, float, float, float]]] = field(default_factory=list)
    truth: dict[int, list[tuple[float, float, float, float]]] = field(default_factory=dict)

    def ap(self, threshold: float) -> float:
        n_truth = sum(len(v) for v in self.truth.values())
        if n_truth == 0:
            return float("nan")
        if not self.predictions:
            return 0.0
        order = sorted(self.predictions, key=lambda p: -p[0])
        used = {img: np.zeros(len(boxes), bool) for img, boxes in self.truth.items()}
        tp = np.zeros(len(order))
        for k, (_, img, box) in enumerate(order):
            gts = self.truth.get(img, [])
            if not gts:
                continue
            ious = np.array([iou(box, g) for g in gts])
            ious[used[img]] = -1.0
            j = int(np.argmax(ious))
            if ious[j] >= threshold:
                used[img][j] = True
                tp[k] = 1.0
        ctp = np.cumsum(tp)
        recall = ctp / n_truth
        precision = ctp / np.arange(1, len(order) + 1)
        return average_precision(recall, precision)


class DetectionScore:
    """Accumulates images, then reports mAP50 and mAP50-95 per class."""

    def __init__(self, classes: Iterable[str]) -> None:
        self.classes = list(classes)
        self.records = {c: ClassRecord() for c in self.classes}
        self.images = 0

    def add(
        self, truth: dict[str, tuple[float, float, float, float]], predictions: Iterable, ignore: Iterable[str] = ()
    ) -> None:
        """``truth``: name -> box of the visible objects; ``predictions``: Detections of one image.

        Predictions of a label in ``ignore`` (objects barely visible) are dropped.
        """
        ignore = set(ignore)
        img = self.images
        self.images += 1
        for name, box in truth.items():
            if name in self.records:
                self.records[name].truth.setdefault(img, []).append(tuple(box))
        for d in predictions:
            if d.label in self.records and d.label not in ignore:
                self.records[d.label].predictions.append((float(d.score), img, tuple(d.box)))

    def per_class(self) -> dict[str, dict[str, float]]:
        out = {}
        for name, rec in self.records.items():
            aps = np.array([rec.ap(t) for t in IOU_THRESHOLDS])
            out[name] = {
                "mAP50": float(aps[0]),
                "mAP50-95": float(np.mean(aps)),
                "instances": int(sum(len(v) for v in rec.truth.values())),
            }
        return out


def error_summary(errors: Sequence[float]) -> dict[str, float | int | None]:
    """Median, 95th percentile and mean of 3D errors (m)."""
    e = np.asarray(errors, dtype=float)
    if e.size == 0:
        return {"n": 0, "median_m": None, "p95_m": None, "mean_m": None}
    return {
        "n": int(e.size),
        "median_m": float(np.median(e)),
        "p95_m": float(np.percentile(e, 95)),
        "mean_m": float(np.mean(e)),
    }
