"""What an object detector offers (``factory(**options)``), and the conventions a detection meets.

* ``label``: the scene object's name (``scene.objects[i].name``) when the detector knows it, else ``<colour>_<kind>``;
* ``box``: (x0, y0, x1, y1) in pixels of the frame it was given (x right, y down); ``score`` in [0, 1];
* ``position``: the centre in world coordinates (m, the simulator's frame), lifted with ``frame.depth`` and
  ``frame.camera``, or None when it could not be (announce ``"3d"`` when it always is).
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from .records import Detection, Frame


@runtime_checkable
class Detector(Protocol):
    """Frame -> detections (empty: none found); ``simulator`` is for detectors that read ground truth."""

    name: str

    def detect(self, frame: Frame, simulator: Any | None = None) -> list[Detection]: ...
