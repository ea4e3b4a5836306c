"""The grid ledger under concurrent ``poel experiment`` calls: one update at a time, no call's runs lost."""

from __future__ import annotations

import fcntl
import json
import multiprocessing as mp
import threading
import time

from poel_trainer.experiment import ledger
from poel_trainer.experiment.grid import GridRun
from poel_trainer.launch import LaunchSpec


def _run(name: str) -> GridRun:
    return GridRun(name.rsplit("-s", 1)[0], LaunchSpec(logdir=f"runs/{name}", method="lexa"))


def _record_many(where: str, prefix: str, n: int) -> None:
    for i in range(n):
        ledger.record(where, [_run(f"{prefix}-s{i}")])


def test_an_update_waits_for_the_lock_holder(tmp_path):
    ledger.record(tmp_path, [_run("lexa-s0")])
    with open(tmp_path / ledger.LOCK, "a") as held:
        fcntl.flock(held.fileno(), fcntl.LOCK_EX)  # another call is mid-update
        done = threading.Event()
        worker = threading.Thread(target=lambda: (ledger.record(tmp_path, [_run("alan-s0")]), done.set()))
        worker.start()
        time.sleep(0.3)
        assert not done.is_set()  # blocked, not writing over the holder's update
        fcntl.flock(held.fileno(), fcntl.LOCK_UN)
    worker.join(timeout=10)
    assert done.is_set()
    names = [d["spec"]["logdir"] for d in json.loads((tmp_path / ledger.LEDGER).read_text())]
    assert names == ["runs/lexa-s0", "runs/alan-s0"]


def test_two_processes_recording_at_once_lose_nothing(tmp_path):
    ctx = mp.get_context("spawn")
    procs = [ctx.Process(target=_record_many, args=(str(tmp_path), prefix, 60)) for prefix in ("lexa", "alan")]
    for p in procs:
        p.start()
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    names = {r.spec.logdir for r in ledger.read(tmp_path)}
    assert names == {f"runs/{m}-s{i}" for m in ("lexa", "alan") for i in range(60)}
