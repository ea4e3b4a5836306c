"""YOLO-format datasets rendered from any simulator backend.

Layout (what ultralytics reads)::

    DIR/data.yaml                      class names, train and val folders
    DIR/images/{train,val}/SIM_000123.png
    DIR/labels/{train,val}/SIM_000123.txt   "class cx cy w h" per object, normalised
    DIR/meta.json                      how it was made (simulators, seeds, size, counts)

Labels are the boxes of the segmentation masks, the same boxes the oracle
detector reports. Scenes come from :class:`placements.Sampler` through the
Simulator protocol only; appearance jitter is done on the image.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image
from poel_task_tabletop.scene import Scene

from poel_core.errors import ConfigError
from poel_core.records import Frame

from .augment import Jitter, jitter_frame
from .placements import Mix, Sampler

#: Objects with fewer visible pixels than this (at 160 x 160; scaled by area) are not labelled.
MIN_PIXELS_160 = 6


def class_names(scene: Scene) -> list[str]:
    """Class index -> object name: cubes then boxes, the scene's order."""
    return [o.name for o in scene.objects]


def min_pixels(width: int, height: int) -> int:
    return max(1, round(MIN_PIXELS_160 * width * height / (160 * 160)))


def render_size(sim: Any, size: int) -> tuple[int, int]:
    """(width, height) with the scene camera's aspect ratio and ``size`` pixels across."""
    cam = sim.scene.camera
    return size, max(1, round(size * cam.height / cam.width))


@dataclass
class Sample:
    """One rendered scene with its labels (boxes in pixels) and ground truth.

    ``faint`` names objects with a few visible pixels, too few to label: a
    detection of one is neither right nor wrong.
    """

    frame: Frame
    boxes: dict[str, tuple[float, float, float, float]]
    situations: dict[str, str]
    state: Any
    faint: frozenset[str] = frozenset()


def sample_scenes(
    sim: Any,
    n: int,
    seed: int,
    size: int,
    jitter: Jitter | None = Jitter(),
    mix: Mix = Mix(),
    depth: bool = False,
    stream: int = 0,
) -> Any:
    """Yield ``n`` random :class:`Sample` s from ``sim``, reproducible from (``seed``, ``stream``).

    Give each simulator of a dataset its own ``stream`` so they do not show
    the same placements; held-out sets use a different ``seed``.
    """
    from poel_detector_oracle import segmentation_boxes

    w, h = render_size(sim, size)
    base = sim.reset(seed=seed)
    sampler = Sampler(sim.scene, sim.camera(w, h), mix)
    names = class_names(sim.scene)
    for i in range(n):
        rng = np.random.default_rng([seed, stream, i])
        state, situations = sampler.sample(base, rng)
        sim.set_state(state)
        frame = sim.render(width=w, height=h, depth=depth, segmentation=True)
        if jitter is not None:
            rgb, seg = jitter_frame(frame.rgb, frame.segmentation, rng, jitter)
            frame = Frame(rgb, frame.camera, frame.depth, seg, frame.seg_ids)
        boxes = segmentation_boxes(frame, names, min_pixels(w, h))
        faint = frozenset(segmentation_boxes(frame, names, 1)) - set(boxes)
        yield Sample(frame, boxes, situations, sim.get_state(), faint)


def yolo_label(box: Sequence[float], width: int, height: int, cls: int) -> str:
    """One YOLO label line: class, box centre and size, normalised by the image size."""
    x0, y0, x1, y1 = box
    cx, cy, bw, bh = (x0 + x1) / 2 / width, (y0 + y1) / 2 / height, (x1 - x0) / width, (y1 - y0) / height
    return f"{cls} {cx:.6f} {cy:.6f} {bw:.6f} {bh:.6f}"


def write_dataset(
    simulators: Sequence[str],
    n: int,
    out: str | Path,
    size: int = 160,
    seed: int = 0,
    val_fraction: float = 0.1,
    jitter: bool = True,
    make_simulator: Callable[[str], Any] | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Render ``n`` images split over ``simulators`` into ``out``; returns the meta record."""
    if n < 2:
        raise ConfigError(f"a dataset needs at least 2 images, got -n {n}", "pass -n 2 or more (one goes to val)")
    if not simulators:
        raise ConfigError("no simulator given", "pass --sim pybullet (or a comma-separated list)")
    if make_simulator is None:
        from poel_core.registry import create

        def make_simulator(name: str) -> Any:
            return create("simulator", name)

    out = Path(out)
    names: list[str] | None = None
    counts: Counter[str] = Counter()
    situations: Counter[str] = Counter()
    split_counts: Counter[str] = Counter()
    per_sim = [n // len(simulators) + (k < n % len(simulators)) for k in range(len(simulators))]
    for stream, (sim_name, count) in enumerate(zip(simulators, per_sim, strict=True)):
        sim = make_simulator(sim_name)
        try:
            sim_names = class_names(sim.scene)
            if names is not None and sim_names != names:
                raise ConfigError(f"simulator {sim_name!r} has objects {sim_names}, others {names}",
                                  "build one dataset per scene")
            names = sim_names
            n_val = max(1, round(count * val_fraction))
            for i, s in enumerate(sample_scenes(sim, count, seed, size, Jitter() if jitter else None, stream=stream)):
                split = "val" if i < n_val else "train"
                stem = f"{sim_name}_{seed:04d}_{i:06d}"
                (out / "images" / split).mkdir(parents=True, exist_ok=True)
                (out / "labels" / split).mkdir(parents=True, exist_ok=True)
                Image.fromarray(s.frame.rgb).save(out / "images" / split / f"{stem}.png")
                h, w = s.frame.rgb.shape[:2]
                lines = [yolo_label(b, w, h, names.index(k)) for k, b in s.boxes.items()]
                (out / "labels" / split / f"{stem}.txt").write_text("\n".join(lines) + ("\n" if lines else ""))
                counts.update(s.boxes.keys())
                situations.update(s.situations.values())
                split_counts[split] += 1
                if progress and (i + 1) % 100 == 0:
                    progress(f"{sim_name}: {i + 1}/{count} images")
        finally:
            sim.close()
    assert names is not None
    yaml_lines = [f"path: {out.resolve()}", "train: images/train", "val: images/val", "names:"]
    yaml_lines += [f"  {i}: {name}" for i, name in enumerate(names)]
    (out / "data.yaml").write_text("\n".join(yaml_lines) + "\n")
    meta = {
        "simulators": list(simulators),
        "images": n,
        "split": dict(split_counts),
        "size": size,
        "seed": seed,
        "jitter": jitter,
        "names": names,
        "labels_per_class": {k: counts.get(k, 0) for k in names},
        "cube_situations": dict(situations),
    }
    (out / "meta.json").write_text(json.dumps(meta, indent=2) + "\n")
    return meta
