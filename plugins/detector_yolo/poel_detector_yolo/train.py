"""Training YOLOv9 from scratch on a generated dataset, on the CPU, offline.

The model is built from ``yolov9t.yaml`` (no pretrained weights exist here);
augmentation keeps hue shifts tiny because colour is what tells the cubes
apart, and keeps scale changes small because the cubes are already small.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from poel_core.errors import ConfigError

from .assigner import smaller_box_wins
from .offline import yolo_class

#: Ultralytics training arguments that are ours, not its defaults.
TRAIN_ARGS: dict[str, Any] = {
    "device": "cpu",
    "amp": False,
    "plots": False,
    "workers": 0,
    "cache": "ram",
    "hsv_h": 0.004,
    "hsv_s": 0.3,
    "hsv_v": 0.3,
    "degrees": 0.0,
    "translate": 0.08,
    "scale": 0.25,
    "fliplr": 0.5,
    "mosaic": 1.0,
    "optimizer": "AdamW",
    "lr0": 0.002,
    "warmup_epochs": 1.0,
}


def train(
    data: str | Path,
    epochs: int = 40,
    imgsz: int = 160,
    batch: int = 16,
    out: str | Path = "runs/detector",
    name: str = "train",
    model: str = "yolov9t.yaml",
    seed: int = 0,
    ship_to: str | Path | None = None,
    verbose: bool = True,
    hours: float | None = None,
    init: str | Path | None = None,
    **overrides: Any,
) -> Path:
    """Train and return the path of the best checkpoint; copy it to ``ship_to`` if given.

    ``hours`` gives a wall-clock budget instead: ultralytics then re-plans the
    number of epochs (and the learning-rate schedule) after the first one so
    that training ends on time, which is how a shared CPU is best used.
    ``init`` starts from a checkpoint instead of the ``model`` definition.
    """
    data_yaml = Path(data) / "data.yaml"
    if not data_yaml.exists():
        raise ConfigError(
            f"no dataset at {data} (missing data.yaml)",
            "make one with 'poel detector dataset --sim pybullet -n 2000 -o DIR', or pass --sim to train",
        )
    if epochs < 1:
        raise ConfigError(f"--epochs must be at least 1, got {epochs}", "pass --epochs 1 or more")
    if imgsz % 32:
        raise ConfigError(f"--imgsz must be a multiple of 32 (the network's stride), got {imgsz}", "try 128 or 160")
    if init is not None and not Path(init).exists():
        raise ConfigError(f"no checkpoint at {init}", "pass --init a .pt file written by 'poel detector train'")
    YOLO = yolo_class(verbose)
    net = YOLO(str(init) if init is not None else model)
    args = TRAIN_ARGS | {"close_mosaic": max(1, min(epochs // 5, 3))}
    if init is not None:
        args["warmup_epochs"] = 0.0  # the weights are trained already
    args |= overrides
    if hours is not None:
        if hours <= 0:
            raise ConfigError(f"--hours must be positive, got {hours}", "pass e.g. --hours 0.5")
        args["time"] = hours
        args["close_mosaic"] = 1  # the epoch count is re-planned after epoch 1: only "the last one" is safe
    with smaller_box_wins():
        net.train(
            data=str(data_yaml.resolve()),
            epochs=epochs,
            imgsz=imgsz,
            batch=batch,
            project=str(Path(out).resolve()),
            name=name,
            exist_ok=True,
            seed=seed,
            verbose=verbose,
            **args,
        )
    best = Path(net.trainer.best)
    if not best.exists():
        best = Path(net.trainer.last)
    if ship_to is not None:
        ship_to = Path(ship_to)
        ship_to.parent.mkdir(parents=True, exist_ok=True)
        ship(best, ship_to)
    return best


_PATH_ARGS = ("model", "data", "project", "save_dir")


def ship(checkpoint: str | Path, target: str | Path) -> Path:
    """Copy a trained checkpoint for distribution, without this machine's paths or git state.

    ultralytics stores the training arguments (dataset and output paths,
    absolute) and the repository's git state in the checkpoint; a shipped
    file keeps only the paths' last parts, so it names nothing a user's
    clone does not have.
    """
    import torch

    ckpt = torch.load(checkpoint, map_location="cpu", weights_only=False)  # our own training output
    arg_sets = [ckpt.get("train_args")] + [getattr(ckpt.get(k), "args", None) for k in ("model", "ema")]
    for args in arg_sets:
        if isinstance(args, dict):
            for key in _PATH_ARGS:
                if isinstance(args.get(key), str):
                    args[key] = Path(args[key]).name
    ckpt["git"] = None
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    torch.save(ckpt, target)
    return target
