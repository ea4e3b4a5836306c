"""``<TABLE>_runtime``: a run's wall time split into its training rate and the time outside training steps."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from poel_trainer.experiment.runtime import run_runtime, runtime_markdown, runtime_rows


def _metrics(path: Path, extra: dict[int, float], rate: float = 0.01, resume_at: int | None = None) -> Path:
    """A run whose log rows come every 100 steps at ``rate`` s/step, ``extra[step]`` seconds added there."""
    path.mkdir(parents=True)
    rows, wall = [], 0.0
    for step in range(100, 4100, 100):
        wall += 100 * rate + extra.get(step, 0.0)
        rows.append({"step": step, "perf/wall_s": wall})
        if step == resume_at:  # a resumed run logs its step again
            rows.append({"step": step, "perf/wall_s": wall})
    rows.insert(3, {"step": 350, "eval/all": 0.5})  # rows without the clock are not intervals
    (path / "metrics.jsonl").write_text("\n".join(json.dumps(r) for r in rows) + "\n")
    return path


def test_evaluations_are_counted_outside_the_training_rate(tmp_path):
    run = run_runtime(_metrics(tmp_path / "a", {1000: 5.0, 3000: 3.0}, resume_at=2000))
    assert run["steps"] == 4000
    assert run["wall_s"] == pytest.approx(40.0 + 8.0)
    assert run["train_ms_per_step"] == pytest.approx(10.0)
    assert run["outside_s"] == pytest.approx(8.0)
    assert run["outside_share"] == pytest.approx(8.0 / 48.0)


def test_a_slower_phase_is_training_not_outside(tmp_path):
    """The physics gets dearer once the arm touches the cubes: the local rate follows it."""
    path = tmp_path / "b"
    path.mkdir()
    rows, wall = [], 0.0
    for step in range(100, 6100, 100):
        wall += 100 * (0.01 if step <= 3000 else 0.02)
        rows.append({"step": step, "perf/wall_s": wall})
    (path / "metrics.jsonl").write_text("\n".join(json.dumps(r) for r in rows))
    run = run_runtime(path)
    assert run["outside_s"] == pytest.approx(0.0, abs=1e-9)
    assert run["wall_s"] == pytest.approx(90.0)


def test_rows_per_method_and_the_table(tmp_path):
    a = _metrics(tmp_path / "a", {1000: 5.0})
    b = _metrics(tmp_path / "b", {}, rate=0.02)
    short = tmp_path / "c"
    short.mkdir()
    (short / "metrics.jsonl").write_text(json.dumps({"step": 100, "perf/wall_s": 1.0}) + "\n")
    rows = runtime_rows({"lexa": [{"path": str(a)}, {"path": str(b)}, {"path": str(short)}]})
    (row,) = rows
    assert row["n"] == 2  # a run with too few rows is left out
    assert row["wall_min"][1] == pytest.approx(45.0 / 60) and row["wall_min"][2] == pytest.approx(80.0 / 60)
    assert row["train_ms_per_step"][0] == pytest.approx(15.0)
    text = runtime_markdown(rows)
    assert "| lexa | 2 | 4,000 | 1.0 (0.8-1.3) | 15.0 (10.0-20.0) | 6% |" in text
