"""How each method's reaches end at its last checkpoint: reached, cube knocked away, or short.

Why: a reaching goal is met when the end effector ends within
``REACH_RADIUS`` of the cube where the cube is then, and its goal image puts
the hand 6 cm from the cube, so a miss is either an arm that stops a few
centimetres off or one that hits the cube on its way. Success and the final
distance alone do not tell the two apart; the evaluation's ``cube_moves``
(how far the goal's cube got from its start) does. The table reads each
run's ``eval-final.json`` (``poel eval RUN --episodes 3 --json``, written by
``poel experiment --diagnostics``); runs without one are left out.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .diagnose import MOVED
from .results import markdown_table, read_record

#: A cube that moved more than this (m, mean over a goal's episodes) was knocked, not left where it was:
#: the threshold ``poel diagnose`` counts a moved cube by.
KNOCKED_M = MOVED
FINAL_EVAL = "eval-final.json"


def reach_outcomes(result: Mapping[str, Any], knocked: float = KNOCKED_M) -> dict[str, list[float]]:
    """One evaluation's reaching goals by outcome: ``reached`` / ``knocked`` / ``short`` -> final distances (m).

    ``reached``: every episode met the goal; otherwise ``knocked`` when the goal's cube moved more than
    ``knocked`` on average, else ``short``.
    """
    out: dict[str, list[float]] = {"reached": [], "knocked": [], "short": []}
    moves = result.get("cube_moves") or {}
    for name, success in result["goals"].items():
        if name not in moves or not name.startswith("reach"):
            continue
        kind = "reached" if success >= 1.0 else ("knocked" if moves[name] > knocked else "short")
        out[kind].append(float(result["distances"][name]))
    return out


def outcome_rows(groups: Mapping[str, Sequence[Mapping[str, Any]]]) -> list[dict[str, Any]]:
    """Per method (group of runs): runs with an ``eval-final.json``, reaching goals and their outcomes."""
    rows = []
    for label, runs in groups.items():
        found = [e for r in runs if (e := read_record(Path(r["path"]) / FINAL_EVAL)) is not None]
        if not found:
            continue
        merged: dict[str, list[float]] = {"reached": [], "knocked": [], "short": []}
        for result in found:
            for kind, dists in reach_outcomes(result).items():
                merged[kind] += dists
        rows.append({"method": label, "runs": len(found), "goals": sum(len(v) for v in merged.values()),
                     **{kind: len(v) for kind, v in merged.items()}, "short_distances": sorted(merged["short"])})
    return rows


def outcomes_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The table, with a note on what each column counts."""
    def cells(r: Mapping[str, Any]) -> list[str]:
        d = r["short_distances"]
        span = f" ({d[0]:.3f})" if len(d) == 1 else (f" ({d[0]:.3f}-{d[-1]:.3f})" if d else "")
        return [r["method"], str(r["runs"]), str(r["goals"]), str(r["reached"]), str(r["knocked"]),
                f"{r['short']}{span}"]

    head = ["method", "runs", "reaching goals", "all episodes reached", "cube knocked away",
            "short, cube still (mean final distance, m)"]
    lines = [markdown_table(head, map(cells, rows)), ""]
    lines.append(f"Reaching goals at each run's last checkpoint ({FINAL_EVAL}), per run and goal: every episode "
                 f"reached; not every one, and the goal's cube moved more than {KNOCKED_M * 100:.0f} cm on average "
                 "(knocked away); not every one, the cube still (short).")
    return "\n".join(lines)


def write_outcomes(rows: Sequence[Mapping[str, Any]], out_stem: str | Path) -> list[Path]:
    """``<stem>.md`` and ``<stem>.json``."""
    from .results import write_md_json

    return write_md_json(outcomes_markdown(rows), rows, out_stem)
