"""Results as data: ``poel export`` copies only the small files, and plots and tables read exports as live runs."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest
from poel_trainer.experiment import paper_grid
from poel_trainer.experiment.export import downsample_rows, export_run, export_runs
from poel_trainer.experiment.grid import completed_in, export_dir
from poel_trainer.experiment.ray_runner import RUNNING_ELSEWHERE, _task, run_grid
from poel_trainer.experiment.results import focus_from_rows, focus_segments, load_run
from poel_trainer.launch import LaunchSpec, launch
from poel_trainer.run.rundir import RunDir

from poel_core.cli import main
from poel_core.errors import PoelError

GOALS = 'run.eval_goals=["posture_home","reach_blue","push_blue_0"]'
OVERRIDES = [GOALS, "run.eval_every=40"]


def _spec(logdir: Path, steps: int, resume: bool = False) -> LaunchSpec:
    return LaunchSpec(sim="pybullet", agent="lexa", preset="smoke", method="poel",
                      purpose="learn to manipulate blue objects", steps=steps, logdir=str(logdir), resume=resume,
                      overrides=list(OVERRIDES), progress=False)


@pytest.fixture(scope="module")
def live(tmp_path_factory) -> Path:
    """A POEL smoke run that was resumed once (two focus-counting segments), 160 env steps."""
    run = tmp_path_factory.mktemp("live") / "poel-blue-s0"
    launch(_spec(run, 80), log=lambda s: None)
    launch(_spec(run, 160, resume=True), log=lambda s: None)
    return run


def _files(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*") if p.is_file()}


def test_export_copies_only_results(live, tmp_path):
    info = export_run(live, tmp_path / "out" / "poel-blue-s0")
    out = tmp_path / "out" / "poel-blue-s0"
    evals = {str(p.relative_to(live)) for p in (live / "eval").glob("step_*.json")}
    assert len(evals) >= 3  # steps 40, 80, 120, 160
    steps = sorted((live / "media").glob("step_*"))
    assert len(steps) >= 2  # every evaluation writes its media; only the newest travels with the results
    media = {str(p.relative_to(live)) for p in steps[-1].iterdir()}
    assert any(m.endswith(".png") for m in media)
    assert _files(out) == {"run.json", "purpose.json", "complete.json", "metrics.jsonl"} | evals | media
    assert (live / "replay").is_dir() and (live / "checkpoints").is_dir() and (live / "tb").is_dir()
    assert info["last_eval"] == 160 and info["evals"] == len(evals)
    assert (out / "run.json").read_text() == (live / "run.json").read_text()


def test_export_reads_back_exactly_like_the_live_run(live, tmp_path):
    out = export_runs([live], tmp_path / "exp")[0]["to"]
    a, b = load_run(live), load_run(out)
    assert a.pop("path") != b.pop("path")
    assert a == b
    assert len(focus_segments([json.loads(x) for x in (live / "metrics.jsonl").read_text().splitlines()])) == 2


def test_plot_on_export_equals_plot_on_live(live, tmp_path):
    info = export_runs([live], tmp_path / "exp", max_rows=5)[0]
    out = info["to"]
    assert info["metrics_kept"] < info["metrics_rows"]  # downsampled, yet every focus row kept (below)
    assert len((Path(out) / "metrics.jsonl").read_text().splitlines()) == info["metrics_kept"]
    for name, run in (("live", live), ("export", out)):
        assert main(["plot", str(run), "-o", str(tmp_path / f"{name}.png"), "--table", str(tmp_path / name)]) == 0
    live_rows, export_rows = (json.loads((tmp_path / f"{n}.json").read_text()) for n in ("live", "export"))
    assert live_rows == export_rows
    assert (tmp_path / "live.md").read_text() == (tmp_path / "export.md").read_text()
    assert live_rows[0]["steps"] == 160 and live_rows[0]["near blue_cube"][0] > 0
    # the runtime table: the run's own clock survives the downsampling (its last row is kept)
    live_time, export_time = (json.loads((tmp_path / f"{n}_runtime.json").read_text())[0]["runs"][0]
                              for n in ("live", "export"))
    assert live_time["wall_s"] > 0 and export_time["wall_s"] == live_time["wall_s"]
    # the per-goal table: each goal the run evaluates, alike from the live run and its export
    live_goals, export_goals = (json.loads((tmp_path / f"{n}_goals.json").read_text()) for n in ("live", "export"))
    last_eval = json.loads(sorted((live / "eval").glob("step_*.json"))[-1].read_text())
    assert live_goals == export_goals and set(live_goals[0]["goals"]) == set(last_eval["goals"])
    table = (tmp_path / "live_goals.md").read_text()
    assert "| push_blue_0 |" in table and "posture_home" not in table


def test_export_removes_stale_evaluations(live, tmp_path):
    dest = tmp_path / "poel-blue-s0"
    (dest / "eval").mkdir(parents=True)
    (dest / "eval" / "step_0000099999.json").write_text("{}")  # from an earlier attempt at the run
    export_run(live, dest)
    assert not (dest / "eval" / "step_0000099999.json").exists()


def test_export_refuses_a_non_run_and_colliding_names(tmp_path):
    with pytest.raises(PoelError, match="is not a run directory"):
        export_run(tmp_path, tmp_path / "out")
    for d in ("a/run", "b/run"):
        (tmp_path / d).mkdir(parents=True)
        (tmp_path / d / "run.json").write_text("{}")
    with pytest.raises(PoelError, match="share the directory name 'run'"):
        export_runs([tmp_path / "a/run", tmp_path / "b/run"], tmp_path / "out")


def _rows(n: int, reset_at: int) -> list[dict]:
    """A metrics log whose focus counters restart at row ``reset_at`` (a resume)."""
    rows = []
    for i in range(n):
        k = i if i < reset_at else i - reset_at
        rows.append({"step": 10 * i, "focus/explorer_steps": 5.0 * (k + 1),
                     "focus/blue_cube/near": 0.2 if i < reset_at else 0.6, "focus/blue_cube/lifts": float(k)})
    return rows


def test_downsample_keeps_focus_segments_and_ends():
    rows = _rows(2000, reset_at=1200)
    kept = downsample_rows(rows, 500)
    assert len(kept) == 500
    assert kept[0] == rows[0] and kept[-1] == rows[-1] and rows[1199] in kept
    assert [r["step"] for r in kept] == sorted(r["step"] for r in kept)
    assert focus_from_rows(kept) == focus_from_rows(rows)
    assert downsample_rows(rows[:300], 500) == rows[:300]


def test_focus_combines_resumed_segments():
    rows = _rows(10, reset_at=6)  # segment 1: 30 explorer steps at 0.2; segment 2: 20 steps at 0.6
    focus = focus_from_rows(rows)
    assert focus["focus/explorer_steps"] == 50.0
    assert focus["focus/blue_cube/near"] == pytest.approx((0.2 * 30 + 0.6 * 20) / 50)
    assert focus["focus/blue_cube/lifts"] == 5.0 + 3.0


def _grid(root: Path, steps: int):
    return paper_grid(str(root), preset="smoke", steps=steps, seeds=1, lexa_seeds=0, only=["poel-blue"],
                      overrides=OVERRIDES)


def test_grid_skips_a_run_complete_in_its_export_without_ray(live, tmp_path, capsys, monkeypatch):
    (run,) = _grid(tmp_path / "runs", 160)
    exp = tmp_path / "docs" / "grid"
    assert completed_in(run, exp) is None
    export_run(live, export_dir(run, exp))  # a run committed by an earlier session; no live directory here
    assert completed_in(run, exp) == "export"
    assert completed_in(_grid(tmp_path / "runs", 200)[0], exp) is None  # a longer grid needs more steps
    monkeypatch.setitem(__import__("sys").modules, "ray", None)  # nothing to run: ray is not needed
    rows = run_grid([run], export=exp)
    assert rows[0]["status"] == "complete (skipped)" and rows[0]["complete"] == "export"

    args = ["experiment", "--grid", "paper", "--only", "poel-blue", "--seeds", "1", "--config", "smoke",
            "--steps", "160", "--root", str(tmp_path / "runs"), "--export", str(exp)]
    for opt in OVERRIDES:
        args += ["--set", opt]
    assert main([*args, "--dry-run"]) == 0
    assert f"complete in {export_dir(run, exp)}" in capsys.readouterr().out
    assert main([*args, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["runs"][0]["complete"] == "export"
    table = json.loads((exp / "results.json").read_text())
    assert table[0]["method"] == "poel [blue_cube]" and table[0]["steps"] == 160
    assert (exp / "figure2.png").stat().st_size > 0 and not (tmp_path / "runs" / "poel-blue-s0").exists()
    assert not (exp / "results_vs_lexa.json").exists()  # no LEXA runs in this grid: nothing to compare with


def test_grid_tables_cover_the_runs_of_earlier_calls(live, tmp_path, capsys, monkeypatch):
    """A grid finished in batches: each call's tables hold every complete run its ledger records."""
    exp, root = tmp_path / "docs" / "grid", tmp_path / "runs"
    for name in ("poel-blue-s0", "poel-blue-starts-only-s0"):  # committed by earlier sessions
        export_run(live, exp / name)
    monkeypatch.setitem(__import__("sys").modules, "ray", None)  # every run is complete: nothing to run
    base = ["experiment", "--grid", "paper", "--seeds", "1", "--config", "smoke", "--steps", "160",
            "--root", str(root), "--export", str(exp), "--json"]
    for opt in OVERRIDES:
        base += ["--set", opt]

    def seeds() -> int:
        return sum(row["seeds"] for row in json.loads((exp / "results.json").read_text()))

    assert main([*base, "--only", "poel-blue"]) == 0
    capsys.readouterr()
    assert seeds() == 1
    assert main([*base, "--only", "poel-blue-starts-only"]) == 0  # a later batch of the same grid
    capsys.readouterr()
    assert seeds() == 2  # the first batch's run is still in the tables
    ledger = json.loads((exp / "grid.json").read_text())
    assert [Path(r["spec"]["logdir"]).name for r in ledger] == ["poel-blue-s0", "poel-blue-starts-only-s0"]
    assert main([*base, "--only", "poel-blue"]) == 0  # launched again: listed once, tables unchanged
    capsys.readouterr()
    assert len(json.loads((exp / "grid.json").read_text())) == 2 and seeds() == 2
    assert main([*base, "--only", "poel-blue", "--dry-run"]) == 0  # the rest of the grid is listed too
    out = capsys.readouterr().out.split("other runs of this grid")
    assert len(out) == 2 and "poel-blue-starts-only-s0" in out[1] and "complete in" in out[1]

    (exp / "grid.json").write_text("[{")  # a damaged ledger stops the call and is left as it was
    assert main([*base, "--only", "poel-blue"]) == 2
    err = capsys.readouterr().err
    assert "grid.json is not a grid ledger" in err and "restore it from git" in err
    assert (exp / "grid.json").read_text() == "[{"


def test_grid_resumes_a_run_from_its_live_checkpoint(tmp_path, capsys):
    root = tmp_path / "runs"
    (short,) = _grid(root, 40)
    assert _task(short.to_dict()["spec"])["status"] == "done"  # session 1 ends at env step 40
    (run,) = _grid(root, 80)
    assert completed_in(run) is None
    args = ["experiment", "--grid", "paper", "--only", "poel-blue", "--seeds", "1", "--config", "smoke",
            "--steps", "80", "--root", str(root), "--dry-run"]
    for opt in OVERRIDES:
        args += ["--set", opt]
    assert main(args) == 0
    listing = capsys.readouterr().out
    assert "resume from checkpoint" in listing
    assert "40/80 steps" in listing and "last log" in listing  # how far session 1 got, from its metrics
    assert _task(run.to_dict()["spec"])["status"] == "done"  # session 2 continues it
    steps = [json.loads(x)["step"] for x in (Path(run.spec.logdir) / "metrics.jsonl").read_text().splitlines()]
    assert steps == sorted(steps) and steps.count(20) == 1  # continued at 40, not restarted from 0
    assert completed_in(run) == "live"


def test_export_cli(live, tmp_path, capsys):
    copy = tmp_path / "lexa-s0"
    shutil.copytree(live, copy)
    assert main(["export", str(live), str(copy), "--to", str(tmp_path / "out"), "--json"]) == 0
    done = json.loads(capsys.readouterr().out)
    assert [Path(d["to"]).name for d in done] == ["poel-blue-s0", "lexa-s0"]
    assert not (tmp_path / "out" / "lexa-s0" / "replay").exists()
    assert main(["export", str(tmp_path / "nothing"), "--to", str(tmp_path / "out")]) == 2


def test_a_run_stopped_by_its_time_limit_is_complete(tmp_path):
    (run,) = _grid(tmp_path / "runs", 1000)
    path = Path(run.spec.logdir)
    (path / "eval").mkdir(parents=True)
    cfg = {"run": {"steps": 1000, "time_limit": 5}}
    (path / "run.json").write_text(json.dumps({"sim": "pybullet", "agent": "lexa", "seed": 0, "config": cfg}))
    (path / "eval" / "step_0000000060.json").write_text("{}")
    rows = [{"step": 40, "perf/wall_s": 3.0}, {"step": 60, "perf/wall_s": 4.0}, {"step": 60, "eval/all": 0.0}]
    (path / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert completed_in(run) is None  # killed before its time was up: resume it
    rows[1]["perf/wall_s"] = 5.2
    (path / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert completed_in(run) is None  # live: evaluated, but its final checkpoint may be missing
    assert completed_in(run, export=tmp_path / "runs") == "export"  # as results, its time ran out at step 60
    (path / "complete.json").write_text(json.dumps({"step": 60, "checkpoint": "ckpt_0000000060",
                                                    "reason": "time_limit"}))
    assert completed_in(run) == "live"  # its final checkpoint is on disk


def test_grid_leaves_a_run_another_process_is_writing_to_it(tmp_path, capsys, monkeypatch):
    """A second call while an earlier one still runs a run: listed as running, not resumed, not failed."""
    (run,) = _grid(tmp_path / "runs", 80)
    args = ["experiment", "--grid", "paper", "--only", "poel-blue", "--seeds", "1", "--config", "smoke",
            "--steps", "80", "--root", str(tmp_path / "runs")]
    for opt in OVERRIDES:
        args += ["--set", opt]
    monkeypatch.setitem(__import__("sys").modules, "ray", None)  # the held run is the only one: nothing to run
    with RunDir(run.spec.logdir).lock():  # the writer, as the earlier call's Ray worker would hold it
        assert main([*args, "--dry-run"]) == 0
        assert f"running now (PID {os.getpid()})" in capsys.readouterr().out
        (row,) = run_grid([run])
        assert row["status"] == RUNNING_ELSEWHERE and row["pid"] == os.getpid()
        assert main(args) == 0
        out = capsys.readouterr().out
        assert f"RUNNING ELSEWHERE {run.spec.logdir}: PID {os.getpid()}" in out and "FAILED" not in out
    assert main([*args, "--dry-run"]) == 0  # the writer gone (its lock with it): the run is to run again
    assert "to run" in capsys.readouterr().out
