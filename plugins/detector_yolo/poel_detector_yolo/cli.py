"""The plugin's commands: ``detector dataset|train|eval`` and ``bench detector``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from poel_core.cli import output
from poel_core.errors import ConfigError
from poel_core.registry import get_registry


def sim_list(text: str) -> list[str]:
    names = [s.strip() for s in text.split(",") if s.strip()]
    if not names:
        raise ConfigError("--sim is empty", "pass a simulator name, e.g. --sim pybullet")
    return names


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


# ---------------------------------------------------------------- dataset
def dataset_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sim", default="pybullet", help="simulator backend(s), comma-separated (default: pybullet)")
    p.add_argument("-n", type=int, default=2000, help="number of images, split over the simulators (default: 2000)")
    p.add_argument("-o", "--out", required=True, help="output folder")
    p.add_argument("--size", type=int, default=160, help="image width in pixels (default: 160)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the placements (default: 0)")
    p.add_argument("--val-fraction", type=float, default=0.1, help="share of images for validation (default: 0.1)")
    p.add_argument("--no-jitter", action="store_true", help="no lighting, colour or camera jitter")


def dataset_run(args: argparse.Namespace) -> int:
    from .dataset import write_dataset

    meta = write_dataset(sim_list(args.sim), args.n, args.out, args.size, args.seed, args.val_fraction,
                         not args.no_jitter, progress=_log)
    print(json.dumps(meta, indent=2))
    return 0


# ---------------------------------------------------------------- train
def train_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--data", required=True, help="dataset folder (made with 'poel detector dataset')")
    p.add_argument("--epochs", type=int, default=40, help="training epochs (default: 40)")
    p.add_argument("--imgsz", type=int, default=160, help="network input size, a multiple of 32 (default: 160)")
    p.add_argument("--batch", type=int, default=16, help="batch size (default: 16)")
    p.add_argument("--hours", type=float, help="wall-clock budget; epochs are re-planned to fit it")
    p.add_argument("--out", default="runs/detector", help="where ultralytics writes its run (default: runs/detector)")
    p.add_argument("--name", default="train", help="run name under --out (default: train)")
    p.add_argument("--model", default="yolov9t.yaml", help="model definition (default: yolov9t.yaml)")
    p.add_argument("--init", help="start from this checkpoint instead of --model (fine-tuning)")
    p.add_argument("--lr0", type=float, help="initial learning rate (default: 0.002)")
    p.add_argument("--sim", help="generate the dataset first (if --data is missing) from these simulator(s)")
    p.add_argument("-n", type=int, default=2000, help="images to generate with --sim (default: 2000)")
    p.add_argument("--ship", action="store_true",
                   help="copy the best checkpoint into the package (the default weights)")
    p.add_argument("--weights-out", help="copy the best checkpoint to this path")


def train_run(args: argparse.Namespace) -> int:
    from .train import train
    from .yolo import DEFAULT_WEIGHTS

    if args.sim and not (Path(args.data) / "data.yaml").exists():
        from .dataset import write_dataset

        write_dataset(sim_list(args.sim), args.n, args.data, args.imgsz, progress=_log)
    ship_to = DEFAULT_WEIGHTS if args.ship else args.weights_out
    best = train(args.data, args.epochs, args.imgsz, args.batch, args.out, args.name, args.model, ship_to=ship_to,
                 hours=args.hours, init=args.init, **({"lr0": args.lr0} if args.lr0 else {}))
    print(f"best checkpoint: {best}")
    if ship_to:
        print(f"copied to: {ship_to} ({Path(ship_to).stat().st_size / 1e6:.1f} MB)")
    return 0


# ---------------------------------------------------------------- eval
def eval_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sim", default="pybullet", help="simulator backend(s), comma-separated (default: pybullet)")
    p.add_argument("--detector", default="yolo", help="detector backend (default: yolo)")
    p.add_argument("--weights", help="yolo checkpoint (default: the shipped one)")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="option passed to the detector backend, e.g. tray_search=false (repeatable)")
    p.add_argument("-n", type=int, default=200, help="held-out images per simulator (default: 200)")
    p.add_argument("--seed", type=int, help="seed of the held-out scenes (default: 1000000, never used for training)")
    p.add_argument("--size", type=int, help="frame width given to the detector (default: the detector's own)")
    p.add_argument("--json", action="store_true", help="print JSON")


def _fmt(x: float | None, unit: float = 1.0, digits: int = 3) -> str:
    return "-" if x is None else f"{x * unit:.{digits}f}"


def eval_run(args: argparse.Namespace) -> int:
    from .evaluate import HELD_OUT_SEED, evaluate

    if args.n < 1:
        raise ConfigError(f"-n must be at least 1, got {args.n}", "pass -n 200")
    from poel_core.cli.builtin import parse_options

    registry = get_registry()
    options = ({"weights": args.weights} if args.weights else {}) | parse_options(args.option)
    detector = registry.create("detector", args.detector, **options)
    results = []
    for name in sim_list(args.sim):
        sim = registry.create("simulator", name)
        try:
            r = evaluate(detector, sim, args.n, HELD_OUT_SEED if args.seed is None else args.seed, args.size)
            r["simulator"] = name
            r["options"] = options
            results.append(r)
        finally:
            sim.close()
    if args.json:
        print(json.dumps(results if len(results) > 1 else results[0], indent=2))
        return 0
    for r in results:
        print(f"{r['detector']} on {r['simulator']}: {r['images']} held-out images at {r['size']} px, "
              f"{r['ms_per_frame']:.1f} ms/frame")
        rows = [[k, _fmt(c["mAP50"]), _fmt(c["mAP50-95"]), str(c["instances"]), str(r["not_detected"][k])]
                for k, c in r["classes"].items()]
        print(output.table(["class", "mAP50", "mAP50-95", "instances", "missed"], rows))
        for group in ("cubes", "boxes"):
            e, lo = r["position_error"][group], r["lifting_error_true_boxes"][group]
            print(f"3D error {group}: median {_fmt(e['median_m'], 100, 1)} cm, p95 {_fmt(e['p95_m'], 100, 1)} cm "
                  f"(n={e['n']}; lifting alone on true boxes: median {_fmt(lo['median_m'], 100, 1)} cm, "
                  f"p95 {_fmt(lo['p95_m'], 100, 1)} cm)")
    return 0


# ---------------------------------------------------------------- bench
def bench_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sim", default="pybullet", help="simulator backend (default: pybullet)")
    p.add_argument("--detectors", default="oracle,yolo", help="detectors to time (default: oracle,yolo)")
    p.add_argument("--frames", type=int, default=30, help="frames per detector (default: 30)")
    p.add_argument("--json", action="store_true", help="print JSON")


def bench_run(args: argparse.Namespace) -> int:
    from .bench import bench, summary_rows

    if args.frames < 1:
        raise ConfigError(f"--frames must be at least 1, got {args.frames}", "pass --frames 30")
    registry = get_registry()
    detectors = {name: registry.create("detector", name) for name in sim_list(args.detectors)}
    sim = registry.create("simulator", args.sim)
    try:
        result = bench(sim, detectors, args.frames)
    finally:
        sim.close()
    result["simulator"] = args.sim
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"env step on {args.sim}: {result['env_step_ms']:.2f} ms (physics substeps + 64x64 render)")
    print(output.table(["detector", "ms/frame", "slowdown if every step", "run every k steps for <=2x"],
                       summary_rows(result)))
    return 0
