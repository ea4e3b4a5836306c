"""``<TABLE>_agreement``: the (goal, evaluation) cells whose episodes split, per method and goal category."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from poel_trainer.experiment.agreement import agreement_markdown, agreement_rows
from poel_trainer.experiment.results import load_run

from poel_core.cli import main

MUJOCO_LEXA = Path(__file__).resolve().parents[1] / "docs/results/grid-cpu-100k-q1w3-mujoco/lexa-s0"


def test_cells_are_counted_per_category_and_single_episodes_are_skipped():
    run = {"goal_episodes": [3, 1, 3],
           "goal_records": [{"posture_home": 1.0, "reach_blue": 1 / 3, "push_blue_1": 0.0},
                            {"posture_home": 0.0, "reach_blue": 1.0, "push_blue_1": 1.0},  # one episode: cannot split
                            {"posture_home": 1.0, "reach_blue": 2 / 3, "push_blue_1": 1.0}]}
    rows = {r["category"]: r for r in agreement_rows({"LEXA": [run]})}
    assert list(rows) == ["posture", "reaching", "pushing"]  # the task's order
    assert rows["posture"] == {"method": "LEXA", "category": "posture", "cells": 2, "all_failed": 0.0,
                               "all_succeeded": 1.0, "split": 0.0}
    assert rows["reaching"]["cells"] == 2 and rows["reaching"]["split"] == 1.0
    assert rows["pushing"]["all_failed"] == rows["pushing"]["all_succeeded"] == 0.5
    text = agreement_markdown(list(rows.values()))
    assert "| LEXA | reaching | 2 | 0.00 | 0.00 | 1.00 |" in text


def test_a_committed_run_counts_every_goal_of_every_evaluation():
    run = load_run(MUJOCO_LEXA)
    rows = agreement_rows({"LEXA": [run]})
    evaluations = len(run["goal_records"])
    assert sum(r["cells"] for r in rows) == 24 * evaluations
    for r in rows:
        assert r["all_failed"] + r["all_succeeded"] + r["split"] == pytest.approx(1.0)
    assert agreement_rows({"LEXA": [{"path": "bare"}]}) == []  # a run without records adds nothing
    left_out = load_run(MUJOCO_LEXA, exclude=["push_blue_1", "push_green_1"])
    pushing = next(r for r in agreement_rows({"LEXA": [left_out]}) if r["category"] == "pushing")
    assert pushing["cells"] == 6 * evaluations


def test_poel_plot_writes_the_table(tmp_path, capsys):
    stem = tmp_path / "t"
    assert main(["plot", str(MUJOCO_LEXA), "-o", str(tmp_path / "f.png"), "--table", str(stem), "--last", "4"]) == 0
    assert "episodes split" in capsys.readouterr().out
    rows = json.loads((tmp_path / "t_agreement.json").read_text())
    assert {r["category"] for r in rows} == {"posture", "reaching", "pushing", "pick_place"}
    assert (tmp_path / "t_agreement.md").read_text().startswith("| method | category |")
