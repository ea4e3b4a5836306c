"""What an object detector offers."""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from .records import Detection, Frame


@runtime_checkable
class Detector(Protocol):
    """Frame -> detections with 3D positions.

    ``frame.depth`` and ``frame.camera`` let a detector lift a box to a world
    position; ``simulator`` is passed for detectors that read ground truth
    (the ``oracle`` detector) and is ignored by learned ones.
    """

    name: str

    def detect(self, frame: Frame, simulator: Any | None = None) -> list[Detection]: ...
