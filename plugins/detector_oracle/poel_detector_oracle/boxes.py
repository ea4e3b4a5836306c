"""Axis-aligned boxes from segmentation masks.

Both the oracle and the YOLO dataset writer label objects this way, so the
learned detector is trained on exactly the boxes the oracle reports.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from poel_core.records import Frame


def mask_box(mask: np.ndarray, min_pixels: int = 1) -> tuple[float, float, float, float] | None:
    """(x0, y0, x1, y1) enclosing the True pixels of an (H, W) mask, or None if too few.

    Pixel (row i, column j) covers [j, j + 1) x [i, i + 1), so a one-pixel
    mask at (0, 0) gives (0, 0, 1, 1).
    """
    if int(mask.sum()) < min_pixels:
        return None
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    return float(cols[0]), float(rows[0]), float(cols[-1] + 1), float(rows[-1] + 1)


def segmentation_boxes(
    frame: Frame, names: Iterable[str], min_pixels: int = 1
) -> dict[str, tuple[float, float, float, float]]:
    """Name -> box of every named object with at least ``min_pixels`` visible pixels."""
    out: dict[str, tuple[float, float, float, float]] = {}
    for name in names:
        box = mask_box(frame.mask(name), min_pixels)
        if box is not None:
            out[name] = box
    return out
