"""Success from home against success from near each cube, at a run's last checkpoint.

Why: POEL trains its achiever from episodes that start near the purpose
cube, while the 24 goal images assume the home start. If POEL were better
only where it trained, that would show as success from near the cube above
success from home. ``poel experiment --diagnostics`` writes both evaluations
of the last checkpoint: ``eval-final.json`` (from home) and
``eval-start-<cube>.json`` (``poel eval RUN --start <cube>``); a run is
counted for a cube only when both exist and evaluate the same checkpoint.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .outcomes import FINAL_EVAL
from .results import markdown_table, read_record

#: The goal groups compared, each read for the cube the episodes started near.
GROUPS = ("reaching", "pushing", "pick_place")


def start_rows(groups: Mapping[str, Sequence[Mapping[str, Any]]]) -> list[dict[str, Any]]:
    """Per method and cube colour: runs, and each group's mean success from home and from near the cube."""
    rows = []
    for label, runs in groups.items():
        pairs: dict[str, list[tuple[dict[str, float], dict[str, float]]]] = {}
        for run in runs:
            home = read_record(Path(run["path"]) / FINAL_EVAL)
            if home is None:
                continue
            for f in sorted(Path(run["path"]).glob("eval-start-*.json")):
                near = read_record(f)
                colour = f.stem.removeprefix("eval-start-").removesuffix("_cube")
                if near is None or near.get("checkpoint") != home.get("checkpoint"):
                    continue
                if not any(f"{g}/{colour}" in home["categories"] for g in GROUPS):
                    continue  # a cube no goal is about (the red one)
                pairs.setdefault(colour, []).append((home["categories"], near["categories"]))
        for colour, found in sorted(pairs.items()):
            row: dict[str, Any] = {"method": label, "cube": colour, "runs": len(found)}
            for g in GROUPS:
                key = f"{g}/{colour}"
                row[key] = {"home": float(np.mean([h.get(key, np.nan) for h, _ in found])),
                            "near": float(np.mean([n.get(key, np.nan) for _, n in found]))}
            rows.append(row)
    return rows


def starts_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The table: for each group, success from home then from near the cube."""
    def cells(r: Mapping[str, Any]) -> list[str]:
        pairs = [r[f"{g}/{r['cube']}"] for g in GROUPS]
        return [r["method"], r["cube"], str(r["runs"]), *(f"{p['home']:.2f} / {p['near']:.2f}" for p in pairs)]

    head = ["method", "cube", "runs"] + [f"{g} from home / near" for g in GROUPS]
    lines = [markdown_table(head, map(cells, rows)), ""]
    lines.append(f"Success at each run's last checkpoint on the goals of one cube, mean over runs: from home "
                 f"({FINAL_EVAL}) and from episodes started near that cube (eval-start-<cube>.json), the same "
                 "checkpoint and episodes per goal. The goal images assume the home start.")
    return "\n".join(lines)


def write_starts(rows: Sequence[Mapping[str, Any]], out_stem: str | Path) -> list[Path]:
    """``<stem>.md`` and ``<stem>.json``."""
    from .results import write_md_json

    return write_md_json(starts_markdown(rows), rows, out_stem)
