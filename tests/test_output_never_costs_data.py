"""Output never costs data: a closed stdout or a broken progress bar leaves the final checkpoint and the
completion record, and only that record makes a run complete for ``poel experiment``."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from poel_trainer.experiment.grid import GridRun, completed_in
from poel_trainer.launch import LaunchSpec
from poel_trainer.run import RunOptions, checkpoint, loop, run
from poel_trainer.run.rundir import RunDir

ONE_GOAL = 'run.eval_goals=["posture_home"]'  # one evaluation goal keeps each run to seconds
ARGS = ["run", "--agent", "random", "--config", "smoke", "--steps", "60", "--no-progress", "--set", ONE_GOAL]


def _options(logdir, steps: int = 60, **kw) -> RunOptions:
    return RunOptions(sim="pybullet", agent="random", steps=steps, logdir=str(logdir), overrides=(ONE_GOAL,),
                      **({"progress": False} | kw))


def test_a_closed_stdout_still_gets_the_final_checkpoint_and_exit_141(tmp_path):
    logdir = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "poel_core", *ARGS, "--logdir", str(logdir)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.stdout.close()  # like `| head -0`: every write to stdout fails with EPIPE
    _, err = proc.communicate(timeout=240)
    assert proc.returncode == 141, err[-1500:]
    assert "stdout was closed" in err and "Traceback" not in err
    assert [p.name for p in checkpoint.list_checkpoints(logdir / "checkpoints")][-1] == "ckpt_0000000060"
    assert RunDir(logdir).completion() == {"step": 60, "checkpoint": "ckpt_0000000060", "reason": "steps"}


def test_a_failing_progress_bar_never_stops_the_run(tmp_path, monkeypatch):
    class Broken:
        def update(self, n):
            raise OSError(5, "Input/output error")

        def write(self, text):
            raise OSError(5, "Input/output error")

    monkeypatch.setattr(loop, "_tqdm", lambda total, initial: Broken())
    run(_options(tmp_path / "run", progress=True))
    assert RunDir(tmp_path / "run").completion()["checkpoint"] == "ckpt_0000000060"


def test_only_the_completion_record_makes_a_run_complete(tmp_path, monkeypatch):
    logdir = tmp_path / "run"
    grid_run = GridRun("random", LaunchSpec(agent="random", steps=60, logdir=str(logdir)))
    save = checkpoint.save

    def killed_at(final: int):
        def save_or_die(root, step, state, keep=2, keep_every=0):
            if step == final:
                raise KeyboardInterrupt  # as a kill between the final evaluation and the final checkpoint
            return save(root, step, state, keep, keep_every)
        return save_or_die

    monkeypatch.setattr(checkpoint, "save", killed_at(60))
    with pytest.raises(KeyboardInterrupt):
        run(_options(logdir))
    assert (logdir / "eval" / "step_0000000060.json").exists()  # the final evaluation was written ...
    assert completed_in(grid_run) is None  # ... but the run is not complete: the grid resumes it
    monkeypatch.setattr(checkpoint, "save", save)
    run(_options(logdir, resume=True))
    assert completed_in(grid_run) == "live"
    assert json.loads((logdir / "complete.json").read_text())["step"] == 60
    # a resume that trains on withdraws the record until its own final checkpoint
    monkeypatch.setattr(checkpoint, "save", killed_at(100))
    with pytest.raises(KeyboardInterrupt):
        run(_options(logdir, steps=100, resume=True))
    assert RunDir(logdir).completion() is None
