"""The oracle record declares ``min_pixels`` (``--set detector.min_pixels=N``) with the constructor's default."""

from __future__ import annotations

import inspect

from poel_detector_oracle.oracle import OracleDetector

from poel_core.registry import get_registry


def test_min_pixels_is_declared_and_reaches_the_detector():
    record = get_registry().get("detector", "oracle")
    assert record.option("min_pixels").default == inspect.signature(OracleDetector).parameters["min_pixels"].default
    assert get_registry().create("detector", "oracle", min_pixels=7).min_pixels == 7
