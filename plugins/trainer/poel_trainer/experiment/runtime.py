"""How long each run took, and where the time went: a grid's wall times, read from its runs' metrics.

Why: a grid is planned in batches that fit a working session, and runs that
share a machine slow each other, so the wall time of a run is a result to
report with the machine's state, not a note. The training loop logs
``perf/wall_s`` (the run's own clock, summed over resumes) on every log row.
Between two rows the time per env step is the training's (collection and
updates), except in the intervals where an evaluation or a checkpoint ran:
those take longer. The rolling median of the intervals' rates is the local
training rate (it drifts: the physics costs more once the arm touches the
cubes); what an interval takes beyond it is time outside the training steps
(evaluations, checkpoints, the simulator restarted after a checkpoint).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .results import markdown_table

#: Intervals on each side of one whose training rate the rolling median estimates.
HALF_WINDOW = 5


def run_runtime(path: str | Path) -> dict[str, Any] | None:
    """Wall time, training rate and time outside the training steps of one run (None: too few log rows)."""
    from ..run.metrics import read

    rows = [r for r in read(Path(path) / "metrics.jsonl") if "perf/wall_s" in r]
    if len(rows) < 3:
        return None
    step = np.array([float(r["step"]) for r in rows])  # (R,)
    wall = np.array([float(r["perf/wall_s"]) for r in rows])  # (R,)
    ds, dw = np.diff(step), np.diff(wall)  # (R-1,)
    keep = (ds > 0) & (dw >= 0)  # a resume's first row can repeat a step
    ds, dw = ds[keep], dw[keep]
    rate = dw / ds  # (K,) seconds per env step in each interval
    local = np.array([np.median(rate[max(0, i - HALF_WINDOW): i + HALF_WINDOW + 1]) for i in range(len(rate))])
    outside = float(np.sum(np.clip(dw - local * ds, 0.0, None)))
    total = float(wall[-1])
    return {"path": str(path), "steps": int(step[-1]), "wall_s": total,
            "train_ms_per_step": float(np.median(rate) * 1e3),
            "outside_s": outside, "outside_share": outside / total if total > 0 else 0.0}


def runtime_rows(groups: Mapping[str, Sequence[Mapping[str, Any]]]) -> list[dict[str, Any]]:
    """Per method: its runs' wall times and rates (``runs`` holds each run's own numbers)."""
    out = []
    for label, runs in groups.items():
        found = [r for r in (run_runtime(run["path"]) for run in runs) if r is not None]
        if not found:
            continue
        walls = [r["wall_s"] / 60 for r in found]
        rates = [r["train_ms_per_step"] for r in found]
        out.append({"method": label, "n": len(found), "steps": max(r["steps"] for r in found),
                    "wall_min": (float(np.mean(walls)), float(min(walls)), float(max(walls))),
                    "train_ms_per_step": (float(np.mean(rates)), float(min(rates)), float(max(rates))),
                    "outside_share": float(np.mean([r["outside_share"] for r in found])), "runs": found})
    return out


def runtime_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The table: wall time and its parts per method, with the caveat that the machine's load is not in it."""
    def cells(r: Mapping[str, Any]) -> list[str]:
        wall, rate = r["wall_min"], r["train_ms_per_step"]
        return [r["method"], str(r["n"]), f"{r['steps']:,}", f"{wall[0]:.1f} ({wall[1]:.1f}-{wall[2]:.1f})",
                f"{rate[0]:.1f} ({rate[1]:.1f}-{rate[2]:.1f})", f"{100 * r['outside_share']:.0f}%"]

    head = ["method", "runs", "env steps", "wall time, min (range)", "ms per env step in training (range)",
            "outside the training steps"]
    note = ("Each run's own clock (`perf/wall_s` in metrics.jsonl, summed over resumes; set-up before the first step "
            "not included). Training rate: the median over the run's log intervals. Outside the training steps: what "
            "the intervals take beyond their local rate (a rolling median), i.e. evaluations and checkpoints, as a "
            "share of the wall time. The metrics do not say what else ran on the machine: give that beside the table.")
    return "\n".join([markdown_table(head, map(cells, rows)), "", note])


def write_runtime(rows: Sequence[Mapping[str, Any]], out_stem: str | Path) -> list[Path]:
    """``<stem>.md`` and ``<stem>.json``."""
    from .results import write_md_json

    return write_md_json(runtime_markdown(rows), rows, out_stem)
