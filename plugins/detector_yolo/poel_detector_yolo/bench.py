"""``poel bench detector``: inference time per frame, next to the env step it would slow down.

Frames are 64 x 64 scene-camera frames, as the env produces; the yolo
detector's time includes rendering its own higher-resolution frame. The
``every_k`` figure is how often a detector can run without slowing the env
loop by more than 2x.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from .dataset import sample_scenes


def env_step_ms(sim: Any, steps: int = 30) -> float:
    """Milliseconds of one env step: the physics substeps plus a 64 x 64 render."""
    state = sim.reset(seed=0)
    sim.control(np.asarray(state.joints, dtype=float), 0.0)
    t = time.perf_counter()
    for _ in range(steps):
        sim.step(sim.scene.substeps)
        sim.render()
    return 1000.0 * (time.perf_counter() - t) / steps


def bench(sim: Any, detectors: dict[str, Any], frames: int = 30, seed: int = 7) -> dict:
    step = env_step_ms(sim)
    cam = sim.scene.camera
    out: dict[str, Any] = {"simulator": getattr(sim, "name", type(sim).__name__), "frame": [cam.width, cam.height],
                           "env_step_ms": step, "detectors": {}}
    for name, det in detectors.items():
        times = []
        for sample in sample_scenes(sim, frames + 2, seed, cam.width, jitter=None, depth=True):
            t = time.perf_counter()
            det.detect(sample.frame, simulator=sim)
            times.append(1000.0 * (time.perf_counter() - t))
        times = times[2:]  # the first calls warm caches up
        ms = float(np.median(times))
        out["detectors"][name] = {
            "ms_median": ms,
            "ms_mean": float(np.mean(times)),
            "ms_p95": float(np.percentile(times, 95)),
            "slowdown_every_step": (step + ms) / step,
            "every_k": max(1, math.ceil(ms / step)),
            "render_size": getattr(det, "render_size", cam.width),
        }
    return out


def summary_rows(result: dict) -> Sequence[list[str]]:
    rows = []
    for name, r in result["detectors"].items():
        rows.append([name, f"{r['ms_median']:.2f}", f"{r['slowdown_every_step']:.2f}x", str(r["every_k"])])
    return rows
