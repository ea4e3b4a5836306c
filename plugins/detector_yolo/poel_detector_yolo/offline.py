"""Importing ultralytics so that it never reaches the network.

``YOLO_OFFLINE`` must be set before the first import; training also passes
``amp=False`` (the AMP check downloads a model) and ``plots=False`` (plots
download a font).
"""

from __future__ import annotations

import os
from typing import Any

from poel_core.errors import missing_dependency


def yolo_class(verbose: bool = False) -> Any:
    """The ``ultralytics.YOLO`` class, imported offline.

    ``verbose`` only counts on the first import (ultralytics reads
    ``YOLO_VERBOSE`` once): training asks for its progress log, detection not.
    """
    os.environ["YOLO_OFFLINE"] = "true"
    os.environ.setdefault("YOLO_VERBOSE", "true" if verbose else "false")
    try:
        from ultralytics import YOLO
    except ImportError as exc:
        raise missing_dependency("ultralytics", "detector_yolo", exc) from exc
    return YOLO
