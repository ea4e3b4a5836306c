"""Where an unfinished run stands, read from its metrics: the dry run's listing and the grid's progress bar."""

from __future__ import annotations

import json
from pathlib import Path

from poel_trainer.experiment import paper_grid
from poel_trainer.experiment.progress import describe, run_progress, short
from poel_trainer.experiment.ray_runner import _running


def _run_dir(path: Path, rows: list[tuple[int, float, float]], eval_every: int = 1000, torn: bool = False) -> Path:
    """A run directory whose metrics.jsonl holds ``(step, perf/wall_s, time)`` log rows (plus an eval row)."""
    path.mkdir(parents=True)
    (path / "run.json").write_text(json.dumps({"config": {"run": {"steps": 4000, "eval_every": eval_every}}}))
    lines = [json.dumps({"step": s, "time": t, "perf/wall_s": w, "wm/loss": 1.0}) for s, w, t in rows]
    lines.insert(1, json.dumps({"step": rows[0][0], "time": rows[0][2], "eval/all": 0.5}))  # no clock: not a speed
    text = "\n".join(lines) + "\n"
    (path / "metrics.jsonl").write_text(text + ('{"step": 99' if torn else ""))
    return path


def test_speed_is_taken_over_the_last_evaluation_interval(tmp_path):
    # 10 steps/s up to step 1000, then 20 steps/s: the window (eval_every=1000) sees only the recent speed
    rows = [(0, 0.0, 100.0), (500, 50.0, 150.0), (1000, 100.0, 200.0), (1500, 125.0, 225.0), (2000, 150.0, 250.0)]
    run = _run_dir(tmp_path / "r", rows, torn=True)  # a torn last line (a run writing right now) is skipped
    p = run_progress(run, 4000, now=262.0)
    assert p["step"] == 2000 and p["target"] == 4000 and p["wall_s"] == 150.0
    assert abs(p["steps_per_s"] - 20.0) < 1e-9
    assert abs(p["eta_s"] - 100.0) < 1e-9  # 2,000 steps left at 20/s
    assert abs(p["since_log_s"] - 12.0) < 1e-9 and p["logged_at"] == 250.0
    assert describe(p) == "2,000/4,000 steps, 20.0 steps/s, ~1 min left, last log 12 s ago"
    assert short("lexa-s0", p) == "lexa-s0 2.0k/4.0k ~1m"

    wide = run_progress(_run_dir(tmp_path / "w", rows, eval_every=2000), 4000, now=262.0)
    assert abs(wide["steps_per_s"] - 2000 / 150.0) < 1e-9  # a longer interval averages both speeds


def test_a_finished_or_just_started_run(tmp_path):
    done = run_progress(_run_dir(tmp_path / "d", [(0, 0.0, 10.0), (4000, 400.0, 410.0)]), 4000, now=4010.0)
    assert done["eta_s"] == 0.0 and "left" not in describe(done)
    assert describe(done).endswith("last log 1 h 00 min ago")  # a stopped run shows its age

    one = run_progress(_run_dir(tmp_path / "o", [(250, 3.0, 10.0)]), 4000, now=10.0)
    assert one["steps_per_s"] is None and one["eta_s"] is None  # one row: no speed yet, no guess
    assert describe(one) == "250/4,000 steps, last log 0 s ago"

    (tmp_path / "e").mkdir()
    assert run_progress(tmp_path / "e", 4000) is None and describe(None) == "not started"


def test_the_bar_lists_only_runs_that_logged_during_this_call(tmp_path):
    runs = paper_grid(str(tmp_path / "runs"), preset="smoke", steps=4000, seeds=1, lexa_seeds=1,
                      only=["lexa", "poel-blue"])
    by_name = {Path(r.spec.logdir).name: r for r in runs}
    _run_dir(Path(by_name["lexa-s0"].spec.logdir), [(0, 0.0, 1000.0), (1000, 50.0, 1050.0)])
    # resumed from an earlier call: its last row is older than this call, so it is waiting, not running
    _run_dir(Path(by_name["poel-blue-s0"].spec.logdir), [(0, 0.0, 10.0), (1000, 50.0, 60.0)])
    assert _running(runs, started=500.0) == "lexa-s0 1.0k/4.0k ~2m"
    assert _running(runs, started=5.0) == "poel-blue-s0 1.0k/4.0k ~2m; lexa-s0 1.0k/4.0k ~2m"  # grid order
    assert _running(runs, started=2000.0) == ""
    # the preset's steps (steps=None) are read from run.json: a damaged one leaves its run out, the grid goes on
    (Path(by_name["lexa-s0"].spec.logdir) / "run.json").write_text("{")
    by_preset = paper_grid(str(tmp_path / "runs"), preset="smoke", steps=None, seeds=1, lexa_seeds=1,
                           only=["lexa", "poel-blue"])
    assert _running(by_preset, started=5.0) == "poel-blue-s0 1.0k/4.0k ~2m"


def test_a_running_grid_shows_its_runs_steps_on_the_bar(tmp_path, capsys, monkeypatch):
    """The real driver on local Ray: while the run trains, the bar's line names it with its step."""
    from poel_trainer.experiment import ray_runner

    from poel_core.cli import main

    monkeypatch.setattr(ray_runner, "PROGRESS_EVERY_S", 0.2)
    args = ["experiment", "--grid", "paper", "--only", "lexa", "--seeds", "1", "--lexa-seeds", "1", "--config",
            "smoke", "--steps", "60", "--root", str(tmp_path / "grid"), "--threads", "1"]
    assert main(args) == 0
    bar = capsys.readouterr().err
    assert "lexa-s0 " in bar and "/60" in bar, bar[-2000:]
