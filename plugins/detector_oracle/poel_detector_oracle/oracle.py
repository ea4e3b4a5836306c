"""The oracle detector: what a perfect detector would report.

Boxes come from the simulator's segmentation (re-rendered at the frame's size
when the frame has none) and 3D positions from its ground-truth state, so a
learned detector can be scored against it and CPU runs can skip learned
detection entirely.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from poel_task_tabletop.scene import DEFAULT_SCENE, Scene

from poel_core.errors import ConfigError
from poel_core.records import Detection, Frame

from .boxes import segmentation_boxes


def ground_truth_positions(scene: Scene, simulator: Any | None = None) -> dict[str, np.ndarray]:
    """Name -> world position (3,) of every detectable object.

    Cubes come from the simulator's state; static boxes from their state entry
    when the backend reports one, otherwise from the scene (the floor centre).
    """
    positions = {b.name: np.array(b.position, dtype=float) for b in scene.boxes}
    positions.update({c.name: np.array(c.position, dtype=float) for c in scene.cubes})
    if simulator is not None:
        state = simulator.get_state()
        for name in positions:
            if name in state.objects:
                positions[name] = np.array(state.position(name), dtype=float)
    return positions


class OracleDetector:
    """Ground-truth detections: every scene object with at least ``min_pixels`` visible pixels."""

    name = "oracle"

    def __init__(self, min_pixels: int = 1, scene: Scene | None = None) -> None:
        if int(min_pixels) < 1:
            raise ConfigError(f"min_pixels must be at least 1, got {min_pixels}", "pass min_pixels=1 or more")
        self.min_pixels = int(min_pixels)
        self.scene = scene

    def detect(self, frame: Frame, simulator: Any | None = None) -> list[Detection]:
        scene = self.scene or getattr(simulator, "scene", None) or DEFAULT_SCENE
        if frame.segmentation is None:
            if simulator is None:
                raise ConfigError(
                    "the oracle detector needs a frame with segmentation or the simulator",
                    "render with segmentation=True or pass simulator=...",
                )
            h, w = frame.rgb.shape[:2]
            seg = simulator.render(width=w, height=h, segmentation=True)
            frame = Frame(frame.rgb, frame.camera, frame.depth, seg.segmentation, seg.seg_ids)
        objects = {o.name: o for o in scene.objects}
        boxes = segmentation_boxes(frame, objects, self.min_pixels)
        positions = ground_truth_positions(scene, simulator) if simulator is not None else {}
        out = []
        for name, box in boxes.items():
            pos = positions.get(name)
            obj = objects[name]
            out.append(
                Detection(
                    label=name,
                    box=box,
                    score=1.0,
                    position=None if pos is None else (float(pos[0]), float(pos[1]), float(pos[2])),
                    colour=obj.colour,
                    kind=obj.kind,
                )
            )
        return out
