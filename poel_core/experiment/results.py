"""Read run directories back into curves and tables (mean +- standard error across seeds)."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import PoelError

#: Objects of the focus columns: fraction of explorer steps with the end effector within 15 cm.
FOCUS_OBJECTS = ("red_cube", "green_cube", "blue_cube")

#: The columns of the results table (the paper's goal groups).
TABLE_GROUPS = ("posture", "reaching/blue", "reaching/green", "pushing/blue", "pushing/green",
                "pick_place/blue", "pick_place/green", "all")


def run_label(meta: dict[str, Any]) -> str:
    """``poel [blue_cube]``, ``alan``, ``lexa``: method plus relevant objects."""
    method = meta["config"].get("method", {})
    name = method.get("name") or meta.get("agent", "run")
    if meta.get("agent") == "random":
        name = "random"
    relevant = method.get("relevant") or []
    return f"{name} [{', '.join(relevant)}]" if relevant else name


def load_run(path: str | Path) -> dict[str, Any]:
    """One run: label, evaluation curve (step -> categories) and the last focus metrics."""
    path = Path(path)
    if not (path / "run.json").exists():
        raise PoelError(f"{path} is not a run directory (no run.json)", "pass directories written by 'poel run'")
    meta = json.loads((path / "run.json").read_text())
    curve = []
    for f in sorted((path / "eval").glob("step_*.json")) if (path / "eval").exists() else []:
        data = json.loads(f.read_text())
        curve.append((int(data["step"]), data["categories"]))
    focus: dict[str, float] = {}
    if (path / "metrics.jsonl").exists():
        for line in (path / "metrics.jsonl").read_text().splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut by a kill
            focus |= {k: v for k, v in row.items() if k.startswith("focus/")}
    return {"path": str(path), "label": run_label(meta), "seed": meta.get("seed"), "curve": curve, "focus": focus}


def collect(paths: Iterable[str | Path]) -> dict[str, list[dict[str, Any]]]:
    """Runs grouped by label (one group = one method, its seeds)."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for p in paths:
        run = load_run(p)
        groups.setdefault(run["label"], []).append(run)
    return groups


def mean_se(values: Sequence[float]) -> tuple[float, float]:
    arr = np.asarray(values, dtype=float)
    if arr.size == 0:
        return float("nan"), float("nan")
    se = float(arr.std(ddof=1) / np.sqrt(arr.size)) if arr.size > 1 else 0.0
    return float(arr.mean()), se


def results_table(groups: dict[str, list[dict[str, Any]]]) -> list[dict[str, Any]]:
    """Final success per goal group per method: rows of {method, seeds, group: (mean, se)}."""
    rows = []
    for label, runs in groups.items():
        finals = [r["curve"][-1][1] for r in runs if r["curve"]]
        row: dict[str, Any] = {"method": label, "seeds": len(finals),
                               "steps": max((r["curve"][-1][0] for r in runs if r["curve"]), default=0)}
        for g in TABLE_GROUPS:
            row[g] = mean_se([f[g] for f in finals if g in f])
        for cube in FOCUS_OBJECTS:
            row[f"near {cube}"] = mean_se([r["focus"][f"focus/{cube}/near"] for r in runs
                                           if f"focus/{cube}/near" in r["focus"]])
        rows.append(row)
    return rows


def _columns() -> list[str]:
    return [*TABLE_GROUPS, *(f"near {c}" for c in FOCUS_OBJECTS)]


def _cell(value: tuple[float, float], digits: int) -> str:
    return f"{value[0]:.{digits}f} ± {value[1]:.{digits}f}" if np.isfinite(value[0]) else "-"


def table_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """Success per goal group, then exploration focus (fraction of explorer steps near each cube)."""
    out = []
    for cols, digits in ((list(TABLE_GROUPS), 2), ([f"near {c}" for c in FOCUS_OBJECTS], 3)):
        head = ["method", "seeds", "steps", *cols]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for r in rows:
            cells = [r["method"], str(r["seeds"]), str(r["steps"])] + [_cell(r[c], digits) for c in cols]
            lines.append("| " + " | ".join(cells) + " |")
        out.append("\n".join(lines))
    return "\n\n".join(out)


def table_csv(rows: Sequence[dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["method", "seeds", "steps"] + [f"{g} {s}" for g in _columns() for s in ("mean", "se")])
    for r in rows:
        w.writerow([r["method"], r["seeds"], r["steps"]] + [f"{x:.4f}" for g in _columns() for x in r[g]])
    return buf.getvalue()


def write_tables(rows: Sequence[dict[str, Any]], out_stem: str | Path) -> list[Path]:
    """``<stem>.md``, ``<stem>.csv`` and ``<stem>.json``."""
    stem = Path(out_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    files = [stem.with_suffix(".md"), stem.with_suffix(".csv"), stem.with_suffix(".json")]
    files[0].write_text(table_markdown(rows) + "\n")
    files[1].write_text(table_csv(rows))
    files[2].write_text(json.dumps([{k: (list(v) if isinstance(v, tuple) else v) for k, v in r.items()}
                                    for r in rows], indent=2))
    return files
