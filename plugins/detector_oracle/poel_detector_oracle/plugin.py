"""Entry point of the ``oracle`` detector plugin."""

from __future__ import annotations

from poel_core import DetectorBackend, hookimpl
from poel_core.records import Option


def _make(**options: object):
    from .oracle import OracleDetector

    return OracleDetector(**options)  # type: ignore[arg-type]


@hookimpl
def poel_detectors():
    return [
        DetectorBackend(
            "oracle",
            _make,
            "simulator ground truth: boxes from segmentation, 3D positions from state (fast CPU default)",
            {"3d", "ground_truth", "offline"},
            (Option("min_pixels", int, 1, "smallest visible area (pixels) that counts as a detection"),),
        )
    ]
