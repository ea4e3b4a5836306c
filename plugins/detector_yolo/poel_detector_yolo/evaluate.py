"""``poel detector eval``: accuracy of a detector on held-out simulated images.

Images come from the same scene sampler as the training data but from a
seed range the dataset writer never uses by default, without appearance
jitter (what the agent's camera really shows). Boxes are scored against the
segmentation boxes with COCO-style AP; 3D positions against the simulator's
ground truth. The ``lifting`` entry scores the 3D lifting alone, applied to
the true boxes, so box errors and lifting errors can be told apart.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from .dataset import class_names, sample_scenes
from .lifting import lift
from .metrics import DetectionScore, error_summary

#: First seed of held-out images (datasets use seed 0 unless told otherwise).
HELD_OUT_SEED = 1_000_000


def evaluate(detector: Any, sim: Any, n: int = 200, seed: int = HELD_OUT_SEED, size: int | None = None) -> dict:
    """Score ``detector`` on ``n`` fresh scenes of ``sim`` rendered ``size`` pixels wide."""
    from poel_detector_oracle import ground_truth_positions

    scene = sim.scene
    size = int(size or getattr(detector, "render_size", 0) or scene.camera.width)
    names = class_names(scene)
    cubes = {c.name for c in scene.cubes}
    score = DetectionScore(names)
    errors: dict[str, list[float]] = {"cubes": [], "boxes": []}
    lifting: dict[str, list[float]] = {"cubes": [], "boxes": []}
    missed: dict[str, int] = dict.fromkeys(names, 0)
    seconds = 0.0
    for sample in sample_scenes(sim, n, seed, size, jitter=None, depth=True):
        t = time.perf_counter()
        dets = detector.detect(sample.frame, simulator=sim)
        seconds += time.perf_counter() - t
        score.add(sample.boxes, dets, ignore=sample.faint)
        truth = ground_truth_positions(scene, sim)
        found = {d.label: d for d in dets}  # detectors keep one (the best) per label
        for name, box in sample.boxes.items():
            group = "cubes" if name in cubes else "boxes"
            p = lift(name, box, sample.frame.camera, sample.frame.depth, scene, sample.frame.rgb)
            if p is not None:
                lifting[group].append(float(np.linalg.norm(np.array(p) - truth[name])))
            d = found.get(name)
            if d is None or d.position is None:
                missed[name] += 1
                continue
            errors[group].append(float(np.linalg.norm(np.array(d.position) - truth[name])))
    per_class = score.per_class()
    return {
        "detector": getattr(detector, "name", type(detector).__name__),
        "simulator": getattr(sim, "name", type(sim).__name__),
        "images": n,
        "seed": seed,
        "size": size,
        "classes": per_class,
        "mAP50_min": float(np.nanmin([c["mAP50"] for c in per_class.values()])),
        "mAP50_mean": float(np.nanmean([c["mAP50"] for c in per_class.values()])),
        "mAP50-95_mean": float(np.nanmean([c["mAP50-95"] for c in per_class.values()])),
        "position_error": {k: error_summary(v) for k, v in errors.items()},
        "lifting_error_true_boxes": {k: error_summary(v) for k, v in lifting.items()},
        "not_detected": missed,
        "ms_per_frame": 1000.0 * seconds / max(n, 1),
    }
