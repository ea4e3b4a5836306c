"""Entry point of the ``yolo`` detector plugin: the backend and the detector commands."""

from __future__ import annotations

from poel_core import DetectorBackend, hookimpl


def _make(**options: object):
    from .yolo import YoloDetector

    return YoloDetector(**options)  # type: ignore[arg-type]


@hookimpl
def poel_detectors():
    return [
        DetectorBackend(
            "yolo",
            _make,
            "YOLOv9-t trained in simulation (AGPL-3.0 via ultralytics), 3D from depth",
            {"3d", "learned", "offline"},
        )
    ]


@hookimpl
def poel_commands(register):
    from . import cli

    register("detector dataset", "render a YOLO-format dataset from simulator(s)", cli.dataset_args, cli.dataset_run)
    register("detector train", "train YOLOv9 on a dataset (CPU, offline)", cli.train_args, cli.train_run)
    register("detector eval", "mAP per class and 3D error on held-out images", cli.eval_args, cli.eval_run)
    register("bench detector", "inference time per frame of the detectors", cli.bench_args, cli.bench_run)
