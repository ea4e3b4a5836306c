"""``<TABLE>_goals``: success per goal over a run's last evaluations, and the runs that succeeded at all."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from poel_trainer.experiment.goals import goal_records, goal_rows, goals_markdown, run_goal_success


def _run(path: Path, evals: list[dict[str, float]]) -> dict[str, str]:
    """A run directory whose evaluations, in order, record ``evals`` as their per-goal success."""
    (path / "eval").mkdir(parents=True)
    for i, goals in enumerate(evals):
        record = {"step": (i + 1) * 1000, "goals": goals, "categories": {}}
        (path / "eval" / f"step_{(i + 1) * 1000:010d}.json").write_text(json.dumps(record))
    return {"path": str(path)}


def test_a_run_averages_only_its_last_evaluations(tmp_path):
    run = _run(tmp_path / "a", [{"push_blue_1": 1.0, "reach_blue": 0.0},
                                {"push_blue_1": 0.0, "reach_blue": 1.0},
                                {"push_blue_1": 1 / 3, "reach_blue": 1.0}])
    records = goal_records(run["path"])
    assert run_goal_success(records, last=2) == pytest.approx({"push_blue_1": 1 / 6, "reach_blue": 1.0})
    assert run_goal_success(records, last=1)["push_blue_1"] == pytest.approx(1 / 3)
    assert run_goal_success(records, last=10)["push_blue_1"] == pytest.approx(4 / 9)


def test_older_evaluations_without_goals_are_skipped(tmp_path):
    path = tmp_path / "old"
    run = _run(path, [{"push_green_1": 1.0}])
    (path / "eval" / "step_0000000500.json").write_text(json.dumps({"step": 500, "categories": {}}))
    assert run_goal_success(goal_records(run["path"]), last=4) == {"push_green_1": 1.0}
    assert run_goal_success(goal_records(tmp_path / "none"), last=4) == {}


def test_rows_count_the_runs_that_succeeded_and_the_table_drops_postures(tmp_path):
    a = _run(tmp_path / "a", [{"posture_home": 1.0, "push_blue_1": 0.5, "push_green_1": 0.0}])
    b = _run(tmp_path / "b", [{"posture_home": 1.0, "push_blue_1": 0.0, "push_green_1": 0.0}])
    empty = {"path": str(tmp_path / "c")}  # no evaluations: not counted
    (row,) = goal_rows({"LEXA": [a, b, empty]}, last=1)
    assert row["runs"] == 2
    assert row["goals"]["push_blue_1"] == {"mean": 0.25, "runs_with_success": 1}
    assert row["goals"]["push_green_1"] == {"mean": 0.0, "runs_with_success": 0}
    text = goals_markdown([row])
    assert "| push_blue_1 | 0.25 (1/2) |" in text and "| push_green_1 | 0.00 (0/2) |" in text
    assert "posture_home" not in text and "LEXA (2)" in text
    assert goal_rows({"LEXA": [empty]}) == []


def test_loaded_runs_carry_their_records_and_give_the_same_rows():
    """``load_run`` reads the per-goal records with the curve; the table needs no second read."""
    from poel_trainer.experiment.results import load_run

    path = Path(__file__).resolve().parents[1] / "docs/results/grid-cpu-100k-q1w3-mujoco/lexa-s0"
    run = load_run(path)
    assert len(run["goal_records"]) == len(run["curve"]) and "push_blue_1" in run["goal_records"][-1]
    assert goal_rows({"LEXA": [run]}, last=4) == goal_rows({"LEXA": [{"path": str(path)}]}, last=4)
