"""Finding cubes inside detected trays by their colour, the case YOLO learns last.

A cube's box nests in the tray's, and ultralytics' task-aligned assignment
left early networks predicting the tray there (measured: 0 of 42 held-out
cubes in trays after 4 epochs, still 0 after 3 more with the smaller-box
assignment of :mod:`.assigner`). The shipped checkpoint, trained longer, finds
them itself (cube mAP50 0.96-0.99 with the search off), so the search now only
adds the few it misses. The trays are found reliably, and a tray's inside is
plain grey or brown, so the cubes YOLO did not report (or reported with a
tray's box) are looked for inside each detected tray box by their
chromaticity, the same colour test the 3D lifting uses.
``YoloDetector(tray_search=False)`` turns this off; ``poel detector eval``
reports both.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np
from poel_detector_oracle import mask_box

from .lifting import CHROMA_TOLERANCE

#: Fewest matching pixels (at 160 x 160, scaled by area) for a colour blob to count as a cube.
MIN_PIXELS_160 = 8
#: Darkest pixel (mean of r, g, b in 0..255) whose chromaticity is trusted.
MIN_BRIGHTNESS = 25.0
#: Score given to a cube found this way, relative to the tray's score.
SCORE_FACTOR = 0.5


def colour_mask(rgb: np.ndarray, colour: Iterable[float], tolerance: float = CHROMA_TOLERANCE) -> np.ndarray:
    """(H, W) mask of the pixels of ``rgb`` (H, W, 3) with the chromaticity of ``colour`` (r, g, b)."""
    ref = np.asarray(list(colour), dtype=np.float64)
    ref = ref / max(ref.sum(), 1e-6)
    img = rgb.astype(np.float64)
    total = img.sum(axis=-1, keepdims=True)
    chroma = img / (total + 1e-6)
    return (np.linalg.norm(chroma - ref, axis=-1) < tolerance) & (total[..., 0] / 3 > MIN_BRIGHTNESS)


def search_trays(
    rgb: np.ndarray,
    trays: Iterable[tuple[float, float, float, float]],
    colours: Mapping[str, Iterable[float]],
) -> dict[str, tuple[float, float, float, float]]:
    """Name -> box (pixels of ``rgb``) of each coloured object found inside one of the ``trays`` boxes."""
    h, w = rgb.shape[:2]
    need = max(2, round(MIN_PIXELS_160 * h * w / (160 * 160)))
    found: dict[str, tuple[float, float, float, float]] = {}
    for x0, y0, x1, y1 in trays:
        c0, r0 = max(0, int(np.floor(x0))), max(0, int(np.floor(y0)))
        c1, r1 = min(w, int(np.ceil(x1))), min(h, int(np.ceil(y1)))
        if c1 <= c0 or r1 <= r0:
            continue
        patch = rgb[r0:r1, c0:c1]
        for name, colour in colours.items():
            if name in found:
                continue
            mask = colour_mask(patch, colour)
            box = mask_box(mask, need)
            if box is not None:
                found[name] = (box[0] + c0, box[1] + r0, box[2] + c0, box[3] + r0)
    return found
