"""The shipped checkpoint meets the issue's accuracy targets on held-out scenes of both simulators.

About 7 s per simulator on two CPU cores, so it runs with the fast tests. The
same numbers come from ``poel detector eval --sim pybullet,mujoco -n 200``.
"""

from __future__ import annotations

import pytest
from poel_detector_yolo.evaluate import HELD_OUT_SEED, evaluate

from poel_core.registry import create

MIN_MAP50 = 0.95  # per object
MAX_MEDIAN_M, MAX_P95_M = 0.02, 0.05  # 3D error of the cubes


@pytest.fixture(scope="module")
def detector():
    return create("detector", "yolo")


@pytest.mark.parametrize("sim_name", ["pybullet", "mujoco"])
def test_shipped_checkpoint_meets_the_targets(detector, sim_name):
    sim = create("simulator", sim_name)
    try:
        r = evaluate(detector, sim, n=200, seed=HELD_OUT_SEED)
    finally:
        sim.close()
    low = {k: round(c["mAP50"], 3) for k, c in r["classes"].items() if c["mAP50"] < MIN_MAP50}
    assert not low, f"{sim_name}: mAP50 below {MIN_MAP50}: {low}"
    cubes = r["position_error"]["cubes"]
    assert cubes["median_m"] <= MAX_MEDIAN_M and cubes["p95_m"] <= MAX_P95_M, cubes
