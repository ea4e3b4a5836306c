"""The achiever's pushing episodes, real beside imagined, from each run's ``probe.json``.

Why: no method pushes a cube from home, and success alone cannot say where
the push is lost. ``poel probe`` (run by ``poel experiment --diagnostics``)
writes ``goal_imagination``: for each goal group, the achiever's real episode
and its open-loop episode in the world model, scored by the goal's distance.
This table sets them side by side per method: an imagined push that reaches
the target while the real cube stays put is a world model the achiever
exploits; one that does not move the cube in imagination either is an
achiever that has not learnt to push in its own model.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .results import markdown_table, read_record

#: The goal category compared (reaching is learnt by every method, pick-and-place by none).
CATEGORY = "pushing"
#: The columns, each a mean over runs of the per-run mean over the group's goals (metres).
COLUMNS = {"real_final_m": "cube to target, real", "imagined_final_m": "imagined",
           "real_cube_moved_m": "cube moved, real", "imagined_cube_moved_m": "imagined",
           "real_closest_hand_m": "hand's closest to the cube, real", "imagined_closest_hand_m": "imagined",
           "scripted_imagined_final_m": "scripted actions, imagined"}


def _goal_imagination(run: Mapping[str, Any]) -> dict[str, Any] | None:
    probe = read_record(Path(run["path"]) / "probe.json")
    return probe.get("goal_imagination") if probe else None


def imagination_rows(groups: Mapping[str, Sequence[Mapping[str, Any]]]) -> list[dict[str, Any]]:
    """Per method and cube: runs, the real start distance and each column's mean over runs."""
    rows = []
    for label, runs in groups.items():
        found: dict[str, list[dict[str, float]]] = {}
        for run in runs:
            for key, v in (_goal_imagination(run) or {}).items():
                category, _, cube = key.partition("/")
                if category == CATEGORY and all(c in v for c in COLUMNS):
                    found.setdefault(cube.removesuffix("_cube"), []).append(v)
        for cube, vals in sorted(found.items()):
            row: dict[str, Any] = {"method": label, "group": f"{CATEGORY}/{cube}", "runs": len(vals),
                                   "real_start_m": float(np.mean([v["real_start_m"] for v in vals]))}
            row |= {c: float(np.mean([v[c] for v in vals])) for c in COLUMNS}
            rows.append(row)
    return rows


def imagination_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    head = ["method", "group", "runs", "start", *COLUMNS.values()]
    cells = ([r["method"], r["group"], str(r["runs"]), f"{r['real_start_m']:.3f}", *(f"{r[c]:.3f}" for c in COLUMNS)]
             for r in rows)
    lines = [markdown_table(head, cells), ""]
    lines.append("The achiever's pushing episodes from home at each run's last checkpoint (probe.json's "
                 "goal_imagination), in metres, mean over the group's goals and then over runs: the cube's "
                 "distance to its target at the start and at the end, really and in the world model's open-loop "
                 "imagination of the same policy; how far the cube moved; the hand's closest approach to the cube; "
                 "and the cube's imagined distance at the end when the task's scripted controller's actions "
                 "(which push it onto the target) are fed to the model. A push succeeds within 0.15 m.")
    return "\n".join(lines)


def write_imagination(rows: Sequence[Mapping[str, Any]], out_stem: str | Path) -> list[Path]:
    """``<stem>.md`` and ``<stem>.json``."""
    from .results import write_md_json

    return write_md_json(imagination_markdown(rows), rows, out_stem)
