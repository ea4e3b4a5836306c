"""``--last K``: a run's final success as the mean of its last K evaluations, in the tables and the comparison."""

from __future__ import annotations

import pytest
from poel_trainer.experiment.compare import compare, compare_markdown, final_values
from poel_trainer.experiment.results import final_success, results_table, table_markdown

from poel_core.errors import PoelError


def _run(label, values, relevant=()):
    curve = [(10_000 * (i + 1), {"posture": 1.0, "reaching/blue": v}) for i, v in enumerate(values)]
    return {"label": label, "curve": curve, "focus": {}, "method": label, "relevant": list(relevant),
            "eval_episodes": 3}


def test_final_success_averages_the_last_evaluations():
    run = _run("lexa", [0.0, 1.0, 0.0, 1.0, 1.0])
    assert final_success(run)["reaching/blue"] == 1.0
    assert final_success(run, 2)["reaching/blue"] == 1.0
    assert final_success(run, 4)["reaching/blue"] == pytest.approx(0.75)
    assert final_success(run, 50)["reaching/blue"] == pytest.approx(0.6)  # all there are
    with pytest.raises(PoelError, match="at least 1 evaluation"):
        final_success(run, 0)


def test_tables_and_comparison_use_the_window_and_say_so():
    groups = {"poel [blue_cube]": [_run("poel [blue_cube]", [1, 0, 1, 1], ["blue_cube"]),
                                   _run("poel [blue_cube]", [1, 1, 0, 1], ["blue_cube"])],
              "lexa": [_run("lexa", [0, 1, 0, 0]), _run("lexa", [1, 0, 0, 1])]}
    assert final_values(groups["lexa"], "reaching/blue") == [0.0, 1.0]
    assert final_values(groups["lexa"], "reaching/blue", 4) == [0.25, 0.5]
    rows = results_table(groups, last=4)
    assert rows[0]["reaching/blue"][0] == pytest.approx(0.75) and rows[0]["last"] == 4
    assert "mean over its last 4 evaluations" in table_markdown(rows)
    assert "mean over its last" not in table_markdown(results_table(groups))
    diff = next(r for r in compare(groups, "lexa", last=4) if r["group"] == "reaching/blue")
    assert diff["difference"] == pytest.approx(0.75 - 0.375) and diff["last"] == 4
    assert "mean of the last 4 evaluations" in compare_markdown(compare(groups, "lexa", last=4))
    assert "final evaluation;" in compare_markdown(compare(groups, "lexa"))


def test_the_distance_table_averages_the_same_window_and_marks_runs_without_distances():
    from poel_trainer.experiment.results import final_distance

    with_d = _run("poel [blue_cube]", [0, 0, 1, 1], ["blue_cube"])
    with_d["distance_curve"] = [(step, {"posture": 0.1, "reaching/blue": d})
                                for (step, _), d in zip(with_d["curve"], [0.5, 0.4, 0.08, 0.06], strict=True)]
    assert final_distance(with_d, 2)["reaching/blue"] == pytest.approx(0.07)
    assert final_distance(with_d)["reaching/blue"] == pytest.approx(0.06)
    old = _run("lexa", [0, 1, 0, 0])  # evaluated before distances were recorded
    assert final_distance(old, 4) == {}
    rows = results_table({"poel [blue_cube]": [with_d], "lexa": [old]}, last=2)
    assert rows[0]["distance reaching/blue"][0] == pytest.approx(0.07) and rows[0]["distance seeds"] == 1
    md = table_markdown(rows)
    assert "Final distance to the goal" in md
    poel_line = next(line for line in md.splitlines() if line.startswith("| poel") and "0.070" in line)
    assert "0.100" in poel_line  # posture's joint error
    assert "| lexa | 0 | - |" in md
    # no run with distances: no distance table at all
    assert "Final distance" not in table_markdown(results_table({"lexa": [old]}))
