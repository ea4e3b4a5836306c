"""Is a resumed run the run it would have been? Compare two run directories bit for bit, and resume from
every checkpoint of a reference run to measure it.

What must be identical: the final checkpoint's state (agent weights,
optimiser moments, torch and numpy generators, counters), every replay
chunk it refers to (file bytes), every evaluation file, the completion
record, and every training-log row. Wall-clock numbers are the only
exceptions: ``counters.wall``, the rows' ``time`` and ``perf/*`` keys
measure the machine, not the run.

    python -m poel_trainer.run.resumecheck --agent lexa --steps 160 --every 20 --json
"""

from __future__ import annotations

import argparse
import contextlib
import json
import shutil
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import checkpoint, metrics

#: Values that measure the machine rather than the run.
CLOCK_KEYS = ("time",)
CLOCK_PREFIXES = ("perf/",)


def _walk(a: Any, b: Any, where: str, out: list[tuple[str, float]]) -> None:
    """Append (path, max |a - b|) for every leaf that differs (inf when the shapes or types differ)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b), key=str):
            if k not in a or k not in b:
                out.append((f"{where}/{k}", float("inf")))
            else:
                _walk(a[k], b[k], f"{where}/{k}", out)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _walk(x, y, f"{where}/{i}", out)
    elif isinstance(a, np.ndarray) and isinstance(b, np.ndarray):
        if a.shape != b.shape or a.dtype != b.dtype:
            out.append((where, float("inf")))
        elif a.tobytes() != b.tobytes():
            diff = np.abs(a.astype(np.float64) - b.astype(np.float64)) if a.dtype.kind in "fiub" else np.inf
            out.append((where, float(np.max(diff))))
    elif a != b and not (isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b)):
        out.append((where, abs(a - b) if isinstance(a, (int, float)) and isinstance(b, (int, float)) else float("inf")))


def _clockless(row: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in row.items() if k not in CLOCK_KEYS and not k.startswith(CLOCK_PREFIXES)}


def differences(a: Path, b: Path) -> list[tuple[str, float]]:
    """Every difference between two finished run directories as (what, max absolute difference); [] when
    they are the same run bit for bit (clock readings aside)."""
    out: list[tuple[str, float]] = []
    pa, _, state_a = checkpoint.load_latest(a / "checkpoints")
    pb, _, state_b = checkpoint.load_latest(b / "checkpoints")
    if pa.name != pb.name:
        out.append((f"final checkpoint {pa.name} vs {pb.name}", float("inf")))
    for state in (state_a, state_b):
        state["counters"].pop("wall", None)
    _walk(state_a, state_b, "checkpoint", out)
    for eid in state_a["replay"]["ids"]:
        name = f"ep_{int(eid):08d}"
        fa, fb = sorted((a / "replay" / name).glob("*.npy")), sorted((b / "replay" / name).glob("*.npy"))
        if [f.name for f in fa] != [f.name for f in fb]:
            out.append((f"replay/{name} fields", float("inf")))
            continue
        for x, y in zip(fa, fb, strict=True):
            if x.read_bytes() != y.read_bytes():
                _walk(np.load(x), np.load(y), f"replay/{name}/{x.name}", out)
    for sub in ("eval", "."):
        names = sorted({p.name for d in (a, b) for p in (d / sub).glob("*.json") if p.name != "run.json"})
        for name in names:
            x, y = a / sub / name, b / sub / name
            if not (x.exists() and y.exists()):
                out.append((f"{sub}/{name} exists in one run only", float("inf")))
            elif json.loads(x.read_text()) != json.loads(y.read_text()):
                out.append((f"{sub}/{name}", float("inf")))
    rows_a = [_clockless(r) for r in metrics.read(a / "metrics.jsonl")]
    rows_b = [_clockless(r) for r in metrics.read(b / "metrics.jsonl")]
    if len(rows_a) != len(rows_b):
        out.append((f"metrics.jsonl rows {len(rows_a)} vs {len(rows_b)}", float("inf")))
    for i, (x, y) in enumerate(zip(rows_a, rows_b, strict=False)):
        _walk(x, y, f"metrics.jsonl/{i}(step {x.get('step')})", out)
    return out


def resume_from_each(agent: str, preset: str, steps: int, every: int, overrides: Sequence[str] = (),
                     sim: str = "pybullet", workdir: Path | None = None) -> list[dict[str, Any]]:
    """Train a reference run with a checkpoint every ``every`` steps (all kept), then resume a copy of it from
    each earlier checkpoint to ``steps``; one row per checkpoint: identical or not, and what differs by how much."""
    from .loop import RunOptions, run

    work = Path(workdir or tempfile.mkdtemp(prefix="poel-resumecheck-"))
    sets = [*overrides, f"run.checkpoint_every={every}", "run.keep_checkpoints=100000"]

    def options(logdir: Path, resume: bool) -> RunOptions:
        return RunOptions(sim=sim, agent=agent, preset=preset, steps=steps, logdir=str(logdir), resume=resume,
                          overrides=sets, progress=False)

    ref = work / "reference"
    with contextlib.redirect_stdout(sys.stderr):  # the loop's progress lines: stdout stays for the result
        run(options(ref, False))
    rows = []
    for ckpt in checkpoint.list_checkpoints(ref / "checkpoints")[:-1]:
        copy = work / f"from-{ckpt.name}"
        shutil.copytree(ref, copy, ignore=shutil.ignore_patterns(".lock"))
        for later in checkpoint.list_checkpoints(copy / "checkpoints"):
            if later.name > ckpt.name:
                shutil.rmtree(later)
        (copy / "complete.json").unlink(missing_ok=True)
        with contextlib.redirect_stdout(sys.stderr):
            run(options(copy, True))
        diffs = differences(ref, copy)
        rows.append({"checkpoint": ckpt.name, "identical": not diffs, "differences": len(diffs),
                     "max_abs_diff": max((d for _, d in diffs), default=0.0),
                     "first": [f"{w}: {d:.3g}" for w, d in diffs[:8]]})
        shutil.rmtree(copy)
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m poel_trainer.run.resumecheck", description=__doc__.split("\n\n")[0])
    p.add_argument("--agent", default="lexa")
    p.add_argument("--config", default="smoke")
    p.add_argument("--sim", default="pybullet")
    p.add_argument("--steps", type=int, default=160)
    p.add_argument("--every", type=int, default=20, help="checkpoint every N env steps (default: 20)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--workdir", default=None)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    rows = resume_from_each(args.agent, args.config, args.steps, args.every, args.set, args.sim,
                            Path(args.workdir) if args.workdir else None)
    summary = {"agent": args.agent, "config": args.config, "steps": args.steps, "every": args.every,
               "overrides": args.set, "checkpoints": len(rows), "identical": sum(r["identical"] for r in rows),
               "rows": rows}
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        for r in rows:
            print(f"{r['checkpoint']}: {'identical' if r['identical'] else 'DIFFERS'} "
                  f"(max |diff| {r['max_abs_diff']:.3g}) {'; '.join(r['first'][:3])}")
        print(f"{summary['identical']} of {summary['checkpoints']} resumes bit-identical")
    return 0 if summary["identical"] == summary["checkpoints"] else 1


if __name__ == "__main__":
    sys.exit(main())
