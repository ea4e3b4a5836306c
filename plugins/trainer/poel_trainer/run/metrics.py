"""Run logs: one JSON object per logged step in ``metrics.jsonl``, mirrored to TensorBoard.

The API is one call, ``log(step, {name: number})``, so later stages (focus
metrics, purpose metrics) add their numbers without touching the loop.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from . import tensorboard


class MetricsLog:
    """Append-only metrics for a run directory."""

    def __init__(self, path: Path, tb_dir: Path | None = None) -> None:
        self.path = path
        self.tb = tensorboard.open_writer(tb_dir) if tb_dir is not None else None
        self._f = open(path, "a")

    def log(self, step: int, values: Mapping[str, Any]) -> None:
        """Record scalar ``values`` at env step ``step`` (non-numbers go to the JSON only)."""
        row = {"step": int(step), "time": round(time.time(), 3)}
        for k, v in values.items():
            row[k] = float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v
        self._f.write(json.dumps(row, allow_nan=True) + "\n")
        self._f.flush()
        if self.tb is not None:
            self.tb.scalars(step, {k: v for k, v in row.items() if k not in ("step", "time")})

    def episodes(self, step: int, episodes: Sequence[Any]) -> None:
        """Evaluation media (goal vs final frame per goal, GIFs) to TensorBoard, when it is written."""
        if self.tb is not None and episodes:
            tensorboard.log_episodes(self.tb, step, episodes)

    def close(self) -> None:
        self._f.close()
        if self.tb is not None:
            self.tb.close()


def read(path: Path) -> list[dict[str, Any]]:
    """Every complete row of a metrics file (a torn last line is skipped)."""
    rows = []
    if not path.exists():
        return rows
    for line in path.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return rows


def truncate_after(path: Path, step: int, tb_dir: Path | None = None) -> None:
    """Keep only rows (and TensorBoard events in ``tb_dir``) up to ``step``: a resumed run repeats what came after
    its checkpoint."""
    if tb_dir is not None:
        tensorboard.trim_after(tb_dir, step)
    if not path.exists():
        return
    rows = [r for r in read(path) if r.get("step", 0) <= step]
    tmp = path.with_suffix(".tmp")
    tmp.write_text("".join(json.dumps(r) + "\n" for r in rows))
    os.replace(tmp, path)
