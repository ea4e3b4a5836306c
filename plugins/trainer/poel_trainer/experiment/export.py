"""Results as data: copy the small, meaningful files of run directories into a results tree.

A run directory holds gigabytes of replay and checkpoints that no one should
commit; its results are a few kilobytes. An export keeps exactly what
:func:`poel_trainer.experiment.results.load_run` reads, so ``poel plot`` and
the tables work on ``docs/results/<grid>/<run>/`` from a fresh clone as on
the live run:

    run.json            the full configuration (copied)
    purpose.json        the purpose interpretation, when the run has one (copied)
    complete.json       the run's completion record, when it has one (copied)
    eval/step_*.json    every evaluation (copied)
    metrics.jsonl       the training log, downsampled to at most ``max_rows`` rows
    media/step_*/       the newest evaluation's goal images, final frames and episode GIFs
                        (a few hundred kB), so ``poel report`` shows them from the export

Never replay, checkpoints or TensorBoard files. Downsampling keeps the first
and last row and every row the whole-run focus metrics are computed from (a
resume restarts the focus counters, so each resume's segment counts), so the
focus metrics of the export equal those of the live run.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from poel_core.errors import PoelError

from .results import focus_rows

#: Rows of ``metrics.jsonl`` an export keeps at most (by default).
MAX_ROWS = 500


def downsample_rows(rows: Sequence[dict[str, Any]], max_rows: int = MAX_ROWS) -> list[dict[str, Any]]:
    """At most ``max_rows`` rows (more only when the fixed rows alone exceed it), in their order.

    Fixed: the first and last row and the rows the whole-run focus metrics
    are computed from (:func:`poel_trainer.experiment.results.focus_rows`); the
    rest of the budget goes to rows evenly spaced over the others, so curves
    keep their shape.
    """
    n = len(rows)
    if n <= max_rows:
        return list(rows)
    fixed = {0, n - 1, *focus_rows(rows)}
    others = [i for i in range(n) if i not in fixed]
    budget = max(max_rows - len(fixed), 0)
    picks = {others[int(j)] for j in np.linspace(0, len(others) - 1, budget).round()} if budget else set()
    return [rows[i] for i in sorted(fixed | picks)]


def _write_text(target: Path, text: str) -> None:
    """Write through a temporary file, so a killed export never leaves half a file."""
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(target.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, target)


def export_run(src: str | Path, dest: str | Path, max_rows: int = MAX_ROWS) -> dict[str, Any]:
    """Copy one run's results from ``src`` to ``dest``; returns what was written.

    ``dest``'s evaluation and purpose files are made to match ``src``'s
    exactly (stale ones are removed), so an export never mixes two attempts
    at a run.
    """
    from ..run.metrics import read

    src, dest = Path(src), Path(dest)
    if not (src / "run.json").exists():
        raise PoelError(f"{src} is not a run directory (no run.json)", "pass directories written by 'poel run'")
    if dest.resolve() == src.resolve() or src.resolve() in dest.resolve().parents:
        raise PoelError(f"export target {dest} is inside the run {src}", "choose a directory outside the run")
    dest.mkdir(parents=True, exist_ok=True)
    written = [dest / "run.json"]
    _write_text(dest / "run.json", (src / "run.json").read_text())
    for name in ("purpose.json", "complete.json"):
        if (src / name).exists():
            _write_text(dest / name, (src / name).read_text())
            written.append(dest / name)
        elif (dest / name).exists():
            (dest / name).unlink()  # left by an earlier attempt at the run
    evals = sorted((src / "eval").glob("step_*.json")) if (src / "eval").exists() else []
    names = {f.name for f in evals}
    for f in evals:
        _write_text(dest / "eval" / f.name, f.read_text())
        written.append(dest / "eval" / f.name)
    for stale in (dest / "eval").glob("step_*.json") if (dest / "eval").exists() else []:
        if stale.name not in names:
            stale.unlink()
    written += _export_media(src, dest)
    rows = read(src / "metrics.jsonl")
    kept = downsample_rows(rows, max_rows)
    _write_text(dest / "metrics.jsonl", "".join(json.dumps(r) + "\n" for r in kept))
    written.append(dest / "metrics.jsonl")
    last = max((int(f.stem.split("_")[1]) for f in evals), default=None)
    return {"run": str(src), "to": str(dest), "evals": len(evals), "last_eval": last,
            "metrics_rows": len(rows), "metrics_kept": len(kept), "files": [str(w) for w in written]}


def _export_media(src: Path, dest: Path) -> list[Path]:
    """Copy the newest ``media/step_*`` folder of ``src`` (replacing any older one in ``dest``)."""
    steps = sorted(p for p in (src / "media").glob("step_*") if p.is_dir()) if (src / "media").is_dir() else []
    for stale in (dest / "media").glob("step_*") if (dest / "media").is_dir() else []:
        if not steps or stale.name != steps[-1].name:
            shutil.rmtree(stale)
    if not steps:
        return []
    target = dest / "media" / steps[-1].name
    tmp = target.with_name(target.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(steps[-1], tmp)
    shutil.rmtree(target, ignore_errors=True)
    os.replace(tmp, target)
    return [target / f.name for f in sorted(target.iterdir())]


def export_runs(paths: Iterable[str | Path], to: str | Path, max_rows: int = MAX_ROWS) -> list[dict[str, Any]]:
    """Export every run to ``to/<run directory name>``; names must not collide."""
    paths = [Path(p) for p in paths]
    names = [p.resolve().name for p in paths]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise PoelError(f"two runs share the directory name {dupes[0]!r}; their exports would overwrite each other",
                        "export them to different --to directories")
    return [export_run(p, Path(to) / name, max_rows) for p, name in zip(paths, names, strict=True)]
