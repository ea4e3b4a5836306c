"""The ``yolo`` detector: YOLOv9 trained in simulation, with 3D positions lifted from depth.

Options: ``weights`` (default: the shipped checkpoint), ``conf`` (0.25),
``imgsz`` and ``render_size`` (default: the training size), ``unique``
(one detection per label), ``tray_search`` (see :mod:`.tray_search`),
``threads`` (torch threads for inference, default 1).

The scene camera is 64 x 64, where a cube is about 3 pixels wide. When the
simulator is passed, the detector renders its own frame at ``render_size``
(the resolution it was trained at) with depth, detects there, and reports
boxes scaled back to the pixels of the frame it was given; without the
simulator it upsamples the given frame.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from poel_task_tabletop.scene import DEFAULT_SCENE, Scene

from poel_core.errors import ConfigError
from poel_core.records import Detection, Frame

from .dataset import render_size
from .lifting import lift
from .metrics import iou
from .offline import yolo_class
from .tray_search import SCORE_FACTOR, search_trays

#: The checkpoint shipped with the package (see the README for the command that made it).
DEFAULT_WEIGHTS = Path(__file__).with_name("weights") / "yolov9t-poel.pt"


class YoloDetector:
    """YOLOv9 boxes + depth lifting; at most one detection per label (each object is unique)."""

    name = "yolo"

    def __init__(
        self,
        weights: str | Path | None = None,
        conf: float = 0.25,
        imgsz: int | None = None,
        render_size: int | None = None,
        unique: bool = True,
        tray_search: bool = True,
        threads: int = 1,
        scene: Scene | None = None,
        device: str = "cpu",
    ) -> None:
        path = Path(weights) if weights else DEFAULT_WEIGHTS
        if not path.exists():
            raise ConfigError(
                f"no YOLO checkpoint at {path}",
                "train one with 'poel detector train --data DIR --ship' or pass weights=PATH",
            )
        self.model = yolo_class()(str(path), task="detect")
        args = getattr(self.model, "ckpt", {}).get("train_args", {}) or {}
        trained = int(args.get("imgsz", 160)) if not isinstance(args.get("imgsz"), list) else int(args["imgsz"][0])
        self.weights = path
        self.imgsz = int(imgsz or trained)
        self.render_size = int(render_size if render_size is not None else self.imgsz)
        self.conf = float(conf)
        self.unique = unique
        self.tray_search = tray_search
        self.threads = int(threads)
        self.scene = scene
        self.device = device
        self.names: dict[int, str] = dict(self.model.names)

    def _source(self, frame: Frame, simulator: Any | None) -> Frame:
        """The frame to run on: a fresh higher-resolution render when the simulator is at hand."""
        w = frame.rgb.shape[1]
        if simulator is None or not self.render_size or w >= self.render_size:
            return frame
        rw, rh = render_size(simulator, self.render_size)
        return simulator.render(width=rw, height=rh, depth=True)

    def raw(self, rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Boxes (N, 4) xyxy in pixels of ``rgb`` (H, W, 3), scores (N,), class ids (N,)."""
        import torch

        # The caller's torch threads are put back afterwards (ultralytics' device setup would leave cores - 1 for
        # the whole process). Inference itself uses ``self.threads``: on 2 shared cores a second thread waits
        # for a busy core, and a 160 px frame took 1000 ms with 2 threads against 20 ms with 1.
        threads = torch.get_num_threads()
        torch.set_num_threads(self.threads)
        try:
            result = self.model.predict(
                np.ascontiguousarray(rgb[..., ::-1]), imgsz=self.imgsz, conf=self.conf, device=self.device,
                verbose=False,
            )[0]  # ultralytics reads numpy images as BGR
        finally:
            torch.set_num_threads(threads)
        b = result.boxes
        return b.xyxy.cpu().numpy(), b.conf.cpu().numpy(), b.cls.cpu().numpy().astype(int)

    def detect(self, frame: Frame, simulator: Any | None = None) -> list[Detection]:
        scene = self.scene or getattr(simulator, "scene", None) or DEFAULT_SCENE
        objects = {o.name: o for o in scene.objects}
        src = self._source(frame, simulator)
        boxes, scores, classes = self.raw(src.rgb)
        h, w = frame.rgb.shape[:2]
        scale = w / src.rgb.shape[1]
        found: list[tuple[str, tuple[float, float, float, float], float]] = []  # label, box in src, score
        seen: set[str] = set()
        for k in np.argsort(-scores):
            label = self.names.get(int(classes[k]), str(classes[k]))
            if self.unique and label in seen:
                continue
            seen.add(label)
            found.append((label, tuple(float(c) for c in boxes[k]), float(scores[k])))
        if self.tray_search:
            trays = {b.name for b in scene.boxes}
            tray_hits = [(box, score) for label, box, score in found if label in trays]
            # a "cube" with a tray's box is the nested-box failure: look for the cube itself instead
            found = [f for f in found if f[0] in trays or all(iou(f[1], t) < 0.5 for t, _ in tray_hits)]
            seen = {f[0] for f in found}
            missing = {c.name: c.rgba[:3] for c in scene.cubes if c.name not in seen}
            if missing and tray_hits:
                for label, box in search_trays(src.rgb, [b for b, _ in tray_hits], missing).items():
                    found.append((label, box, SCORE_FACTOR * max(s for _, s in tray_hits)))
        out: list[Detection] = []
        for label, (x0, y0, x1, y1), score in found:
            box = (max(0.0, x0 * scale), max(0.0, y0 * scale), min(float(w), x1 * scale), min(float(h), y1 * scale))
            if box[2] <= box[0] or box[3] <= box[1]:
                continue
            obj = objects.get(label)
            position = lift(label, (x0, y0, x1, y1), src.camera, src.depth, scene, src.rgb)
            out.append(
                Detection(
                    label=label,
                    box=box,
                    score=float(np.clip(score, 0.0, 1.0)),
                    position=position,
                    colour=obj.colour if obj else "",
                    kind=obj.kind if obj else "",
                )
            )
        return out
