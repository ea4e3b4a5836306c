"""``poel plot``'s reach outcomes: reached, cube knocked away, or short, from each run's eval-final.json."""

from __future__ import annotations

import json

from poel_trainer.experiment.outcomes import outcome_rows, outcomes_markdown, reach_outcomes


def _result(reach_blue: tuple[float, float, float], reach_green: tuple[float, float, float]) -> dict:
    """An evaluation with two reaching goals as (success, final distance, cube move) and a pushing goal."""
    return {"goals": {"reach_blue": reach_blue[0], "reach_green": reach_green[0], "push_blue_0": 0.0},
            "distances": {"reach_blue": reach_blue[1], "reach_green": reach_green[1], "push_blue_0": 0.2},
            "cube_moves": {"reach_blue": reach_blue[2], "reach_green": reach_green[2], "push_blue_0": 0.3}}


def test_a_miss_is_knocked_when_the_cube_moved_and_short_when_it_did_not():
    got = reach_outcomes(_result((0.33, 0.16, 0.14), (0.0, 0.115, 0.001)))
    assert got == {"reached": [], "knocked": [0.16], "short": [0.115]}  # the pushing goal is not a reach
    # a goal met in every episode is reached even if the cube was nudged on the way
    assert reach_outcomes(_result((1.0, 0.07, 0.05), (1.0, 0.08, 0.0)))["reached"] == [0.07, 0.08]


def test_rows_count_goals_over_the_runs_that_have_a_final_evaluation(tmp_path):
    runs = []
    for i, result in enumerate([_result((1.0, 0.07, 0.0), (0.0, 0.12, 0.0)),
                                _result((0.0, 0.113, 0.0), (0.67, 0.16, 0.11)), None]):
        d = tmp_path / f"poel-blue-s{i}"
        d.mkdir()
        if result is not None:
            (d / "eval-final.json").write_text(json.dumps(result))
        runs.append({"path": str(d)})
    rows = outcome_rows({"poel [blue_cube]": runs, "lexa": [{"path": str(tmp_path / "none")}]})
    assert len(rows) == 1  # lexa has no eval-final.json: no row
    row = rows[0]
    assert (row["runs"], row["goals"], row["reached"], row["knocked"], row["short"]) == (2, 4, 1, 1, 2)
    assert row["short_distances"] == [0.113, 0.12]
    assert "| poel [blue_cube] | 2 | 4 | 1 | 1 | 2 (0.113-0.120) |" in outcomes_markdown(rows)
