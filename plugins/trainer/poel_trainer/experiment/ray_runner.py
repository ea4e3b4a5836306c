"""Run a grid as Ray tasks: local Ray by default, a cluster with ``address``.

Each task calls :func:`poel_trainer.launch.launch` in a worker; a run whose
directory already holds a run is resumed (from its latest checkpoint), a
complete one is skipped (complete in its run directory, or in the export
directory ``export`` when one is given), one that another process is
writing is left to it, and a failed run is reported without stopping the
others.

A cluster ``address`` that does not answer within :data:`CONNECT_TIMEOUT_S`
is a one-line error before Ray is asked (Ray itself would wait for
minutes), and a watchdog (:mod:`poel_trainer.experiment.reaper`) ends every
process the driver's local Ray started, even when the driver is killed.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from poel_core.errors import ConfigError, MissingDependencyError, PoelError

from . import reaper
from .grid import GridRun, completed_in

#: Seconds a ``--ray-address`` has to accept a connection before the grid gives up.
CONNECT_TIMEOUT_S = 10.0
#: The status of a run another process is writing: this call leaves it alone (not failed, not in the tables).
RUNNING_ELSEWHERE = "running elsewhere (skipped)"
#: Seconds between two refreshes of the progress bar's line of the running runs' steps.
PROGRESS_EVERY_S = 30.0


def check_reachable(address: str, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    """Fail in one line, within ``timeout_s``, when nothing listens at a Ray ``address`` (``HOST:PORT`` or
    ``ray://HOST:PORT``; ``auto`` is left to Ray)."""
    if address in ("auto", "local"):
        return
    host, _, port = address.split("://", 1)[-1].rstrip("/").rpartition(":")
    if not host or not port.isdigit():
        raise ConfigError(f"--ray-address {address!r} is not HOST:PORT",
                          "e.g. --ray-address 10.0.0.5:6379 or ray://10.0.0.5:10001")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s).close()
    except OSError as exc:
        reason = "no answer" if isinstance(exc, TimeoutError) else (exc.strerror or str(exc))
        raise PoelError(f"cannot reach the Ray cluster at {address} within {timeout_s:g} s: {reason}",
                        "start it ('ray start --head'), check the address and port, or leave out --ray-address "
                        "to run on local Ray") from None


def _task(spec_dict: dict[str, Any]) -> dict[str, Any]:
    """The Ray task body: one run, returns its status and final evaluation."""
    import traceback
    from pathlib import Path

    from ..launch import LaunchSpec, launch

    spec = LaunchSpec(**spec_dict)
    spec.resume = (Path(spec.logdir) / "run.json").exists()
    try:
        result = launch(spec, log=lambda s: None)
        return {"logdir": spec.logdir, "status": "done", "categories": result.get("categories", {})}
    except Exception as exc:  # reported per run; the grid goes on
        return {"logdir": spec.logdir, "status": "failed", "error": f"{type(exc).__name__}: {exc}",
                "detail": traceback.format_exc()}


def run_grid(runs: Sequence[GridRun], address: str | None = None, parallel: int = 1,
             threads_per_run: int = 1, progress: bool = True,
             export: str | Path | None = None,
             on_done: Callable[[GridRun, dict[str, Any]], None] | None = None) -> list[dict[str, Any]]:
    """Run every incomplete run of ``runs``; returns one status row per run, in grid order.

    A skipped row says where the complete results are (``complete``: ``live`` or ``export``). A run
    another process is writing now (its directory's lock held: an earlier call's grid still running it)
    is left to that process: its row's status is :data:`RUNNING_ELSEWHERE`, with the writer's ``pid``.
    ``on_done(run, row)`` is called in the driver for every row, skipped ones
    first and then each run as it finishes (to export it at once).
    """
    from ..run.rundir import RunDir

    where = {r.spec.logdir: completed_in(r, export) for r in runs}
    held = {r.spec.logdir: RunDir(r.spec.logdir).holder() for r in runs if where[r.spec.logdir] is None}
    todo = [r for r in runs if where[r.spec.logdir] is None and held[r.spec.logdir] is None]
    rows = {r.spec.logdir: {"logdir": r.spec.logdir, "label": r.label, "status": "complete (skipped)",
                            "complete": where[r.spec.logdir]} for r in runs if where[r.spec.logdir] is not None}
    for logdir, pid in held.items():  # another process (an earlier call's grid, a poel run) is writing it
        if pid is not None:
            rows[logdir] = {"logdir": logdir, "label": next(r.label for r in runs if r.spec.logdir == logdir),
                            "status": RUNNING_ELSEWHERE, "pid": pid}
    if on_done is not None:
        for r in runs:
            if r not in todo:
                on_done(r, rows[r.spec.logdir])
    if todo:  # ray only when something runs: tables from committed results need no ray
        try:
            import ray
        except ImportError as exc:
            raise MissingDependencyError(f"'poel experiment' needs ray, which failed to import: {exc}",
                                         "install it with: pip install 'ray[default]'") from None
        os.environ.setdefault("RAY_DISABLE_IMPORT_WARNING", "1")
        env = {"env_vars": {"OMP_NUM_THREADS": str(threads_per_run)}}
        watchdog = None
        if address:
            check_reachable(address)
            ray.init(address=address, runtime_env=env, log_to_driver=False)
        else:
            watchdog = reaper.start()  # before Ray starts its processes, so it sees every one
            try:
                ray.init(num_cpus=max(1, parallel), include_dashboard=False, runtime_env=env, log_to_driver=False,
                         configure_logging=False)
            except BaseException:
                reaper.stop(watchdog)
                raise
        try:
            task = ray.remote(num_cpus=1)(_task)
            started = time.time()
            pending = {task.remote(_with_threads(asdict(r.spec), threads_per_run)): r for r in todo}
            bar = None
            if progress:
                from tqdm import tqdm

                done_before = sum(where[r.spec.logdir] is not None for r in runs)
                bar = tqdm(total=done_before + len(todo), initial=done_before, unit="run", desc="grid")
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1,
                                   timeout=PROGRESS_EVERY_S if bar is not None else None)
                if bar is not None and not done:  # nothing finished yet: show where the running runs stand
                    bar.set_postfix_str(_running(pending.values(), started), refresh=True)
                for ref in done:
                    run = pending.pop(ref)
                    row = ray.get(ref) | {"label": run.label}
                    rows[run.spec.logdir] = row
                    if on_done is not None:
                        on_done(run, row)
                    if bar is not None:
                        bar.update(1)
                        bar.write(f"{run.label} {run.spec.logdir}: {row['status']}"
                                  + (f" ({row.get('error')})" if row["status"] == "failed" else ""))
            if bar is not None:
                bar.close()
        finally:
            ray.shutdown()
            reaper.stop(watchdog)  # whatever shutdown left (agents) ends now
    return [rows[r.spec.logdir] for r in runs]


def _running(runs: Iterable[GridRun], started: float) -> str:
    """The progress bar's line: the step and time left of each run that has logged since ``started``.

    Runs still waiting for a CPU are left out, those resumed from an earlier
    call too until they log again: their last row is the earlier call's.
    """
    from .grid import final_step
    from .progress import run_progress, short

    out = []
    for r in runs:
        path = Path(r.spec.logdir)
        if not (path / "run.json").exists():
            continue
        try:
            progress = run_progress(path, final_step(r, path))
        except (OSError, ValueError, KeyError, TypeError):  # a file being written or damaged: never stop the grid
            continue
        if progress is not None and progress["logged_at"] >= started:
            out.append(short(path.name, progress))
    return "; ".join(out)


def _with_threads(spec: dict[str, Any], threads: int) -> dict[str, Any]:
    """Cap the agent's torch threads so parallel runs do not oversubscribe the CPU."""
    spec = dict(spec)
    overrides = list(spec.get("overrides", []))
    if not any(o.startswith("agent.threads=") for o in overrides):
        overrides.append(f"agent.threads={threads}")
    spec["overrides"] = overrides
    return spec
