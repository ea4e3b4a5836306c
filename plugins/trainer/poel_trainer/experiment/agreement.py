"""Do a goal's evaluation episodes agree? The noise one evaluation carries, per goal category.

Why: every evaluation episode of a goal starts from the same state (the
goal suite's home pose; both backends' resets are deterministic), so the
episodes of one goal differ only through the agent's own sampling. Where
they nearly always agree, more episodes per goal add little; where they
split, one episode per goal would turn each 0.33 or 0.67 into a 0 or a 1.
Counting, per method and goal category, the (goal, evaluation) cells whose
episodes split says which of the two an evaluation schedule is in, and it
cannot be read from the group means: most cells of a category nobody
solves agree trivially at 0.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .results import markdown_table

#: A cell's mean success this close to 0 or 1 counts as all episodes agreeing.
_EPS = 1e-9
#: The table's columns, in the markdown of ``poel plot`` and the HTML of ``poel report`` alike.
COLUMNS = ("method", "category", "cells", "all episodes failed", "all succeeded", "episodes split")
#: What a cell is, under either table.
NOTE = ("A cell is one goal at one evaluation (eval/step_*.json with two or more episodes per goal); its episodes "
        "start from the same state and differ only through the agent's sampling. Split: some episodes succeeded "
        "and some failed, the cells one episode per goal would misread.")


def cells(row: Mapping[str, Any]) -> list[str]:
    """One row's values as text, in :data:`COLUMNS` order."""
    return [row["method"], row["category"], str(row["cells"]), f"{row['all_failed']:.2f}",
            f"{row['all_succeeded']:.2f}", f"{row['split']:.2f}"]


def agreement_rows(groups: Mapping[str, Sequence[Mapping[str, Any]]]) -> list[dict[str, Any]]:
    """Per method and goal category: cells, and the shares whose episodes all failed, all succeeded or split.

    Runs are :func:`~.results.load_run` records; only evaluations with two
    or more episodes per goal count (one episode cannot split), and goals
    left out with ``--exclude-goal`` are left out here too.
    """
    from poel_core.task import DEFAULT_TASK, get_task

    rows = []
    for label, runs in groups.items():
        counts: dict[str, list[int]] = {}  # category -> [cells, all failed, all succeeded]
        categories: list[str] = []
        for run in runs:
            spec = get_task(run.get("task") or DEFAULT_TASK)
            category = {g.name: g.category for g in spec.goals()}
            categories = categories or list(spec.categories)
            excluded = set(run.get("excluded_goals", ()))
            for episodes, goals in zip(run.get("goal_episodes", ()), run.get("goal_records", ()), strict=True):
                if episodes < 2:
                    continue
                for name, value in goals.items():
                    if name in excluded:
                        continue
                    c = counts.setdefault(category.get(name, "other"), [0, 0, 0])
                    c[0] += 1
                    c[1] += value <= _EPS
                    c[2] += value >= 1 - _EPS
        order = [c for c in categories if c in counts] + sorted(set(counts) - set(categories))
        for cat in order:
            cells, fail, win = counts[cat]
            rows.append({"method": label, "category": cat, "cells": cells, "all_failed": fail / cells,
                         "all_succeeded": win / cells, "split": (cells - fail - win) / cells})
    return rows


def agreement_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """Methods and categories down; the shares across, with a note on what a cell is."""
    return "\n".join([markdown_table(list(COLUMNS), [cells(r) for r in rows]), "", NOTE])


def write_agreement(rows: Sequence[Mapping[str, Any]], out_stem: str | Path) -> list[Path]:
    """``<stem>.md`` and ``<stem>.json``."""
    from .results import write_md_json

    return write_md_json(agreement_markdown(rows), rows, out_stem)
