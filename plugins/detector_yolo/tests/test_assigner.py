"""The nested-box assignment: anchors on a cube inside a tray train the cube, not the tray."""

from __future__ import annotations

import os

import torch
from poel_detector_yolo.assigner import smaller_box_wins
from poel_detector_yolo.offline import yolo_class


def assign():
    """Anchors every 8 px of a 64 px image; a tray box around a cube box; every prediction is the tray."""
    yolo_class()
    from ultralytics.utils.tal import TaskAlignedAssigner

    assert os.environ["YOLO_OFFLINE"] == "true"
    xs = torch.arange(4.0, 64.0, 8.0)
    anchors = torch.stack(torch.meshgrid(xs, xs, indexing="xy"), -1).reshape(-1, 2)  # (64, 2)
    tray, cube = [0.0, 0.0, 64.0, 64.0], [16.0, 16.0, 32.0, 32.0]
    gt_bboxes = torch.tensor([[tray, cube]])  # (1, 2, 4)
    gt_labels = torch.tensor([[[3.0], [0.0]]])
    pd_bboxes = torch.tensor(tray).expand(1, len(anchors), 4).clone()
    pd_scores = torch.full((1, len(anchors), 5), 0.5)
    assigner = TaskAlignedAssigner(topk=64, num_classes=5, alpha=0.5, beta=6.0)
    _, _, _, fg, gt_idx = assigner(pd_scores, pd_bboxes, anchors, gt_labels, gt_bboxes, torch.ones(1, 2, 1))
    on_cube = (anchors[:, 0] > 16) & (anchors[:, 0] < 32) & (anchors[:, 1] > 16) & (anchors[:, 1] < 32)
    assert on_cube.sum() == 4 and fg[0, on_cube].all()
    return gt_idx[0, on_cube]


def test_smaller_box_wins_only_inside_the_context():
    assert (assign() == 0).all()  # ultralytics alone: the tray takes the cube's anchors
    with smaller_box_wins():
        assert (assign() == 1).all()
    assert (assign() == 0).all()  # and the patch is gone afterwards
