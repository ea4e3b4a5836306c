"""Input a user can fix gets one line and exit 2, before any work; a run directory has one writer."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from poel_trainer.run.rundir import RunDir


def _poel(*args: str, timeout: int = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "poel_core", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize(("flags", "message"), [
    (["--set", "replay.batch=0"], "replay.batch must be at least 1"),
    (["--set", "replay.batch=-1"], "replay.batch must be at least 1"),
    (["--set", "replay.batch=4.7"], "expects a whole number"),
    (["--set", "replay.length=0"], "replay.length must be at least 2"),
    (["--set", "run.steps=1.5"], "expects a whole number"),
    (["--set", "agent.model.lr=nan"], "finite number"),
    (["--set", "agent.model.lr=-1"], "positive learning rate"),
    (["--steps", "0"], "trains nothing"),
    (["--steps", "-5"], "trains nothing"),
])
def test_bad_run_options_exit_2_without_a_traceback_or_a_run_directory(tmp_path, flags, message):
    logdir = tmp_path / "run"
    out = _poel("run", "--config", "smoke", "--logdir", str(logdir), "--no-progress", *flags)
    assert out.returncode == 2, out.stderr[-1500:]
    assert message in out.stderr and "Traceback" not in out.stderr
    assert not (logdir / "run.json").exists()  # nothing to clean up before the corrected retry


def test_resume_of_a_missing_run_and_a_file_as_logdir_are_refused(tmp_path):
    out = _poel("run", "--config", "smoke", "--logdir", str(tmp_path / "nothing"), "--resume")
    assert out.returncode == 2 and "holds no run to continue" in out.stderr
    afile = tmp_path / "afile"
    afile.write_text("x")
    out = _poel("run", "--config", "smoke", "--logdir", str(afile))
    assert out.returncode == 2 and "is a file" in out.stderr
    assert afile.read_text() == "x"


def test_a_second_writer_is_refused_with_the_holders_pid_and_the_lock_dies_with_its_holder(tmp_path):
    rd = RunDir(tmp_path / "run")
    with rd.lock():
        out = _poel("run", "--config", "smoke", "--logdir", str(rd.path), "--no-progress")
        assert out.returncode == 2, out.stderr[-1500:]
        assert f"in use by PID {os.getpid()}" in out.stderr
        assert not rd.exists()
    # a holder killed without cleanup: the kernel drops its flock, the next writer takes over
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\nfrom poel_trainer.run.rundir import RunDir\n"
                               f"cm = RunDir({str(rd.path)!r}).lock(); cm.__enter__(); print('held', flush=True)\n"
                               "time.sleep(60)"], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    with pytest.raises(Exception, match="in use by PID"), rd.lock():
        pass
    holder.kill()
    holder.wait()
    with rd.lock():
        assert (rd.path / ".lock").read_text() == str(os.getpid())


def test_the_holder_probe_names_a_live_writer_only_and_never_fails_one(tmp_path):
    rd = RunDir(tmp_path / "run")
    assert rd.holder() is None  # no directory yet
    with rd.lock():
        assert rd.holder() == os.getpid()
    assert (rd.path / ".lock").read_text() == str(os.getpid()) and rd.holder() is None  # the PID stays, the lock not
    import fcntl
    import threading

    probe = os.open(rd.path / ".lock", os.O_RDONLY)
    fcntl.flock(probe, fcntl.LOCK_SH)  # a probe that falls on a writer's start
    threading.Timer(0.2, os.close, (probe,)).start()
    with rd.lock():  # waits the probe out instead of calling the directory in use
        assert rd.holder() == os.getpid()
