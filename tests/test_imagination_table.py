"""``poel plot``'s imagination table: the achiever's pushes real beside imagined, from probe.json."""

from __future__ import annotations

import json

import pytest
from poel_trainer.experiment.imagination import COLUMNS, imagination_markdown, imagination_rows


def _probe(path, real_final, imagined_final, complete=True):
    row = {c: 0.1 for c in COLUMNS} | {"real_start_m": 0.233, "real_final_m": real_final,
                                       "imagined_final_m": imagined_final, "goals": 4}
    if not complete:  # a probe.json written before the hand's closest approach was measured
        row.pop("real_closest_hand_m")
    gi = {"pushing/blue_cube": row, "reaching/blue_cube": row | {"real_final_m": 9.0}}
    path.mkdir()
    (path / "probe.json").write_text(json.dumps({"goal_imagination": gi}))


def test_pushing_rows_average_over_runs_and_leave_out_what_lacks_the_numbers(tmp_path):
    _probe(tmp_path / "a", 0.23, 0.10)
    _probe(tmp_path / "b", 0.21, 0.20)
    _probe(tmp_path / "c", 0.0, 0.0, complete=False)  # left out: a column is missing
    (tmp_path / "d").mkdir()  # no probe.json: left out
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / "probe.json").write_text(json.dumps({"heads": {}}))  # probed before goal_imagination
    rows = imagination_rows({"POEL-blue": [{"path": str(tmp_path / n)} for n in "abcde"]})
    assert [(r["group"], r["runs"]) for r in rows] == [("pushing/blue", 2)]  # reaching is not this table's
    assert rows[0]["real_final_m"] == pytest.approx(0.22) and rows[0]["imagined_final_m"] == pytest.approx(0.15)
    text = imagination_markdown(rows)
    assert "| POEL-blue | pushing/blue | 2 | 0.233 | 0.220 | 0.150 |" in text


def test_no_probe_files_no_rows(tmp_path):
    assert imagination_rows({"LEXA": [{"path": str(tmp_path)}]}) == []
