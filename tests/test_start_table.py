"""``poel plot``'s start table: success from home against from near the cube, at the same checkpoint."""

from __future__ import annotations

import json

from poel_trainer.experiment.starts import start_rows, starts_markdown


def _eval(path, checkpoint, reach_blue, push_blue, start="home"):
    categories = {"reaching/blue": reach_blue, "pushing/blue": push_blue, "pick_place/blue": 0.0,
                  "reaching/green": 1.0, "pushing/green": 0.0, "pick_place/green": 0.0}
    path.write_text(json.dumps({"checkpoint": checkpoint, "start": start, "categories": categories}))


def test_home_and_near_are_paired_per_run_and_cube_at_one_checkpoint(tmp_path):
    runs = []
    for i, (home, near, ckpt) in enumerate([((1.0, 0.0), (0.5, 0.25), "c100"), ((0.0, 0.5), (0.0, 0.75), "c100"),
                                            ((1.0, 1.0), (1.0, 1.0), "c90")]):  # the last: checkpoints differ
        d = tmp_path / f"r{i}"
        d.mkdir()
        _eval(d / "eval-final.json", "c100", *home)
        _eval(d / "eval-start-blue_cube.json", ckpt, *near, start="blue_cube")
        _eval(d / "eval-start-red_cube.json", "c100", 0.0, 0.0, start="red_cube")  # no goal is about red
        runs.append({"path": str(d)})
    runs.append({"path": str(tmp_path / "none")})  # no evaluations at all: left out
    rows = start_rows({"POEL-blue": runs})
    assert [(r["cube"], r["runs"]) for r in rows] == [("blue", 2)]
    assert rows[0]["reaching/blue"] == {"home": 0.5, "near": 0.25}
    assert rows[0]["pushing/blue"] == {"home": 0.25, "near": 0.5}
    assert "| POEL-blue | blue | 2 | 0.50 / 0.25 | 0.25 / 0.50 | 0.00 / 0.00 |" in starts_markdown(rows)
