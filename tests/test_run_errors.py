"""Damaged or foreign checkpoints, a full disk, an unwritable --logdir and an unreachable Ray cluster are one
line on stderr and exit 2, and what was saved before stays intact and resumable."""

from __future__ import annotations

import errno
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from poel_trainer.experiment import reaper
from poel_trainer.experiment.ray_runner import check_reachable
from poel_trainer.run import checkpoint, rundir
from poel_trainer.run.rundir import RunDir

from poel_core.cli.main import main

ONE_GOAL = 'run.eval_goals=["posture_home"]'


def _run(capsys, logdir: Path, *extra: str, agent: str = "random", steps: int = 60) -> tuple[int, str]:
    rc = main(["run", "--agent", agent, "--config", "smoke", "--steps", str(steps), "--logdir", str(logdir),
               "--no-progress", "--set", ONE_GOAL, *extra])
    err = capsys.readouterr().err
    return rc, err


def _one_line(rc: int, err: str) -> str:
    assert rc == 2, err[-2000:]
    assert err.count("\n") == 1 and err.startswith("error: ") and "Traceback" not in err, err
    return err


@pytest.fixture
def random_run(tmp_path, capsys) -> Path:
    """A finished random-agent run with checkpoints at env steps 40 and 60."""
    logdir = tmp_path / "run"
    assert _run(capsys, logdir)[0] == 0
    assert [p.name for p in checkpoint.list_checkpoints(logdir / "checkpoints")] == ["ckpt_0000000040",
                                                                                     "ckpt_0000000060"]
    return logdir


def test_a_checkpoint_of_another_configuration_is_refused_in_one_line(tmp_path, capsys):
    from poel_trainer.run import resolve_config
    from poel_trainer.run.loop import make_agent, make_env

    from poel_core.agent import EnvSpec

    logdir = tmp_path / "small"
    small = ["--set", "run.checkpoint_every=20", "--set", "run.prefill=20", "--set", "agent.model.deter=16"]
    assert _run(capsys, logdir, *small, agent="lexa", steps=20)[0] == 0
    # a checkpoint of the preset's own (larger) model copied in beside it
    cfg = resolve_config("lexa", "smoke", [ONE_GOAL])
    env = make_env("pybullet", cfg)
    other = make_agent("lexa", EnvSpec.from_env(env), cfg, "cpu", 0).state_dict()
    env.close()
    _, state = checkpoint.load(logdir / "checkpoints" / "ckpt_0000000020")
    checkpoint.save(logdir / "checkpoints", 40, state | {"agent": other}, keep=3)
    err = _one_line(*_run(capsys, logdir, *small, "--resume", agent="lexa", steps=60))
    assert "ckpt_0000000040 does not fit this run's agent" in err and "size mismatch" in err
    assert "resume from ckpt_0000000020" in err
    err = _one_line(main(["eval", str(logdir)]), capsys.readouterr().err)  # poel eval reads it the same way
    assert "ckpt_0000000040 does not fit this run's agent" in err


def test_a_state_file_missing_a_key_is_refused_in_one_line(random_run, capsys):
    state_file = random_run / "checkpoints" / "ckpt_0000000060" / "state.json"
    meta = json.loads(state_file.read_text())
    del meta["state"]["rng"]
    state_file.write_text(json.dumps(meta))
    err = _one_line(*_run(capsys, random_run, "--resume", steps=80))
    assert "ckpt_0000000060 has no 'rng'" in err and "resume from ckpt_0000000040" in err


def test_the_hint_names_only_an_intact_checkpoint(random_run, capsys):
    first, last = checkpoint.list_checkpoints(random_run / "checkpoints")
    with open(last / "arrays.npz", "ab") as f:
        f.write(b"x")
    err = _one_line(*_run(capsys, random_run, "--resume", steps=80))
    assert "ckpt_0000000060 is damaged" in err and f"resume from {first.name}" in err
    with open(first / "arrays.npz", "ab") as f:
        f.write(b"x")
    err = _one_line(*_run(capsys, random_run, "--resume", steps=80))
    assert "ckpt_0000000060 is damaged" in err and "no intact checkpoint is left" in err
    assert "resume from" not in err


def _full_disk(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_a_full_disk_at_a_checkpoint_keeps_the_older_ones_and_the_run_resumes(tmp_path, capsys, monkeypatch):
    logdir = tmp_path / "run"
    write = checkpoint._write_arrays
    calls = []

    def fills_up(f, arrays):
        calls.append(1)
        if len(calls) == 2:  # the checkpoint at env step 60
            _full_disk()
        write(f, arrays)

    monkeypatch.setattr(checkpoint, "_write_arrays", fills_up)
    err = _one_line(*_run(capsys, logdir))
    assert "cannot write the checkpoint at env step 60" in err and "the disk is full" in err
    assert "older checkpoints are intact (ckpt_0000000040)" in err
    assert [p.name for p in (logdir / "checkpoints").iterdir()] == ["ckpt_0000000040"]  # no half checkpoint
    assert checkpoint.load(logdir / "checkpoints" / "ckpt_0000000040")[0] == 40
    assert RunDir(logdir).completion() is None
    monkeypatch.setattr(checkpoint, "_write_arrays", write)
    assert _run(capsys, logdir, "--resume")[0] == 0
    assert RunDir(logdir).completion()["step"] == 60


def test_a_full_disk_anywhere_else_is_one_line(tmp_path, capsys, monkeypatch):
    logdir = tmp_path / "run"
    monkeypatch.setattr(rundir.RunDir, "write_json", _full_disk)  # the evaluation file at env step 60
    err = _one_line(*_run(capsys, logdir))
    assert "No space left on device" in err and "--resume" in err
    assert checkpoint.load(logdir / "checkpoints" / "ckpt_0000000040")[0] == 40


def test_an_unwritable_logdir_is_one_line(tmp_path, capsys):
    if os.geteuid() == 0:  # root writes through permissions; sysfs refuses even root
        missing, existing = Path("/sys/poel-run"), Path("/sys/kernel")
    else:
        existing = tmp_path / "locked"
        existing.mkdir(mode=0o500)
        missing = existing / "run"
    err = _one_line(*_run(capsys, missing))
    assert f"cannot create run directory {missing}" in err
    err = _one_line(*_run(capsys, existing))
    assert f"cannot write to run directory {existing}" in err


def test_an_unreachable_ray_address_fails_at_once(tmp_path, capsys):
    t0 = time.time()
    rc = main(["experiment", "--root", str(tmp_path / "grid"), "--agent", "random", "--config", "smoke",
               "--steps", "20", "--only", "lexa", "--lexa-seeds", "1", "--ray-address", "127.0.0.1:9"])
    err = _one_line(rc, capsys.readouterr().err)
    assert "cannot reach the Ray cluster at 127.0.0.1:9 within 10 s" in err
    assert time.time() - t0 < 30
    with pytest.raises(Exception, match="is not HOST:PORT"):
        check_reachable("nonsense")


DRIVER = """
import subprocess, sys, time
from poel_trainer.experiment import reaper
handle = reaper.start(poll_s=0.2)
kids = [subprocess.Popen(["sleep", "300"]),
        subprocess.Popen(["sleep", "300"], start_new_session=True),  # like a daemon in its own session
        subprocess.Popen([sys.executable, "-c", "import subprocess, time; subprocess.Popen(['sleep', '300']); "
                          "time.sleep(300)"])]
time.sleep(1.0)  # a few snapshots
print(" ".join(str(k.pid) for k in kids), flush=True)
time.sleep(300)
"""


def test_the_watchdog_ends_every_process_of_a_killed_driver():
    driver = subprocess.Popen([sys.executable, "-c", DRIVER], stdout=subprocess.PIPE, text=True)
    pids = [int(p) for p in driver.stdout.readline().split()]
    procs = [psutil.Process(p) for p in pids]
    procs += procs[2].children(recursive=True)  # the grandchild
    assert len(procs) == 4
    watchdogs = [c for c in psutil.Process(driver.pid).children() if "reaper" in " ".join(c.cmdline())]
    driver.kill()  # SIGKILL: no cleanup in the driver
    driver.wait()
    _, alive = psutil.wait_procs(procs + watchdogs, timeout=20)
    alive = [p for p in alive if p.status() != psutil.STATUS_ZOMBIE]
    assert not alive, alive
    assert shutil.which("sleep")
    assert reaper.stop(None) is None
