"""The ``yolo`` detector: YOLOv9 trained in POEL's simulators (AGPL-3.0, because of ultralytics).

Importing this package does not import ultralytics; the detector and the
training code do, on first use.
"""

from .lifting import lift

__all__ = ["lift"]
