"""Training-time fix for nested objects: an anchor claimed by two boxes goes to the smaller one.

Cubes sit inside the trays, so every anchor point on a cube in a tray also
lies inside the tray's box. Ultralytics' task-aligned assigner gives such an
anchor to the box its current prediction overlaps most; early in training
that is the tray, the anchor then learns to predict the tray, and the
cube never gets a positive anchor: measured on held-out scenes after four
epochs, 0 of 42 cubes in trays were detected while cubes on the table were.
FCOS resolves the same ambiguity by the smaller area, which is what this
does (only during training; the checkpoint is a plain YOLO model).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator


@contextlib.contextmanager
def smaller_box_wins() -> Iterator[None]:
    """Patch ``TaskAlignedAssigner`` for the duration of a training run."""
    from ultralytics.utils.tal import TaskAlignedAssigner

    original_forward = TaskAlignedAssigner._forward
    original_select = TaskAlignedAssigner.select_highest_overlaps

    def _forward(self, pd_scores, pd_bboxes, anc_points, gt_labels, gt_bboxes, mask_gt, **extra):
        wh = (gt_bboxes[..., 2:4] - gt_bboxes[..., 0:2]).clamp(min=0)  # (b, n_max_boxes, 2), xyxy pixels
        self._poel_area = wh[..., 0] * wh[..., 1]  # (b, n_max_boxes)
        try:
            return original_forward(self, pd_scores, pd_bboxes, anc_points, gt_labels, gt_bboxes, mask_gt, **extra)
        finally:
            self._poel_area = None

    def select_highest_overlaps(self, mask_pos, overlaps, n_max_boxes, align_metric):
        area = getattr(self, "_poel_area", None)
        if area is not None and area.shape == mask_pos.shape[:2]:
            # (b, n_max_boxes, h*w): the original keeps the max of this over boxes for multi-claimed anchors
            overlaps = mask_pos * (1.0 / area.clamp(min=1e-6)).unsqueeze(-1)
        return original_select(self, mask_pos, overlaps, n_max_boxes, align_metric)

    TaskAlignedAssigner._forward = _forward
    TaskAlignedAssigner.select_highest_overlaps = select_highest_overlaps
    try:
        yield
    finally:
        TaskAlignedAssigner._forward = original_forward
        TaskAlignedAssigner.select_highest_overlaps = original_select
