"""Success per goal, not per group: which of a group's goals carry its mean.

Why: a group's success (pushing/blue 0.08) can come from one of its four
goals, and the goals of the two cubes are mirror images in the scene's
layout but not in the arm's (the gripper's fingers sit off its axis), so a
method's gain or loss on one cube may be a property of one goal that every
method shares. Each evaluation file (``eval/step_*.json``) records every
goal's success; this table averages the last ``last`` of them per run, then
over a method's runs, and counts the runs that succeeded at all.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .results import markdown_table


def goal_records(path: str | Path) -> list[dict[str, float]]:
    """Every evaluation's success per goal, in step order (evaluations that predate per-goal records skipped)."""
    files = sorted((Path(path) / "eval").glob("step_*.json"))
    return [r for r in (json.loads(f.read_text()).get("goals") for f in files) if r]


def run_goal_success(records: Sequence[Mapping[str, float]], last: int) -> dict[str, float]:
    """One run's success per goal, the mean of its last ``last`` records ({} when there are none)."""
    records = list(records)[-last:]
    if not records:
        return {}
    names = [g for g in records[-1] if all(g in r for r in records)]
    return {g: float(np.mean([r[g] for r in records])) for g in names}


def goal_rows(groups: Mapping[str, Sequence[Mapping[str, Any]]], last: int = 1) -> list[dict[str, Any]]:
    """Per method: runs, and per goal the mean success over runs and the runs with any success.

    A run is a :func:`~.results.load_run` record, whose ``goal_records`` were
    read with its curve; a bare ``{"path": ...}`` is read here.
    """
    rows = []
    for label, runs in groups.items():
        records = (run["goal_records"] if "goal_records" in run else goal_records(run["path"]) for run in runs)
        found = [s for s in (run_goal_success(r, last) for r in records) if s]
        if not found:
            continue
        names = [g for g in found[0] if all(g in s for s in found)]
        rows.append({"method": label, "runs": len(found), "last": last,
                     "goals": {g: {"mean": float(np.mean([s[g] for s in found])),
                                   "runs_with_success": int(sum(s[g] > 0 for s in found))} for g in names}})
    return rows


def goals_markdown(rows: Sequence[Mapping[str, Any]], skip_prefix: tuple[str, ...] = ("posture_",)) -> str:
    """Goals down, methods across; each cell ``mean (runs with any success / runs)``.

    The posture goals are left out by default: no cube is involved and every
    method solves them, so they add rows without telling methods apart.
    """
    goals = [g for g in rows[0]["goals"] if not g.startswith(skip_prefix)] if rows else []
    goals = [g for g in goals if all(g in r["goals"] for r in rows)]
    head = ["goal"] + [f"{r['method']} ({r['runs']})" for r in rows]
    body = [[g] + [f"{r['goals'][g]['mean']:.2f} ({r['goals'][g]['runs_with_success']}/{r['runs']})" for r in rows]
            for g in goals]
    last = rows[0]["last"] if rows else 1
    lines = [markdown_table(head, body), ""]
    lines.append(f"Success per goal: each run's mean over its last {last} evaluation(s) (eval/step_*.json), then the "
                 "mean over the method's runs; in brackets the runs that succeeded in any episode of those "
                 "evaluations. The posture goals are left out (every method solves them).")
    return "\n".join(lines)


def write_goals(rows: Sequence[Mapping[str, Any]], out_stem: str | Path) -> list[Path]:
    """``<stem>.md`` and ``<stem>.json``."""
    from .results import write_md_json

    return write_md_json(goals_markdown(rows), rows, out_stem)
