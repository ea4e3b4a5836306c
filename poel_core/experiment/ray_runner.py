"""Run a grid as Ray tasks: local Ray by default, a cluster with ``address``.

Each task calls :func:`poel_core.launch.launch` in a worker; a run whose
directory already holds a run is resumed (from its latest checkpoint), a
complete one is skipped (complete in its run directory, or in the export
directory ``export`` when one is given), and a failed run is reported
without stopping the others.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ..errors import MissingDependencyError
from .grid import GridRun, completed_in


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

    A skipped row says where the complete results are (``complete``: ``live`` or ``export``).
    ``on_done(run, row)`` is called in the driver for every row, skipped ones
    first and then each run as it finishes (to export it at once).
    """
    where = {r.spec.logdir: completed_in(r, export) for r in runs}
    todo = [r for r in runs if where[r.spec.logdir] is None]
    rows = {r.spec.logdir: {"logdir": r.spec.logdir, "label": r.label, "status": "complete (skipped)",
                            "complete": where[r.spec.logdir]} for r in runs if r not in todo}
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
        if address:
            ray.init(address=address, runtime_env=env, log_to_driver=False)
        else:
            ray.init(num_cpus=max(1, parallel), include_dashboard=False, runtime_env=env, log_to_driver=False,
                     configure_logging=False)
        try:
            task = ray.remote(num_cpus=1)(_task)
            pending = {task.remote(_with_threads(asdict(r.spec), threads_per_run)): r for r in todo}
            bar = None
            if progress:
                from tqdm import tqdm

                bar = tqdm(total=len(runs), initial=len(runs) - len(todo), unit="run", desc="grid")
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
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
    return [rows[r.spec.logdir] for r in runs]


def _with_threads(spec: dict[str, Any], threads: int) -> dict[str, Any]:
    """Cap the agent's torch threads so parallel runs do not oversubscribe the CPU."""
    spec = dict(spec)
    overrides = list(spec.get("overrides", []))
    if not any(o.startswith("agent.threads=") for o in overrides):
        overrides.append(f"agent.threads={threads}")
    spec["overrides"] = overrides
    return spec
