"""The grid's ledger, ``grid.json``: every run of a grid, across ``poel experiment`` calls.

Why: a grid is finished in batches (``--only alan``, then more LEXA seeds,
then the ablations, often over several sessions), so the runs of one call
are not the grid. Each call adds its runs to the ledger (a run's latest spec
replaces an earlier one for the same directory), and the tables and figures
it writes at the end cover every complete run the ledger holds, not only the
batch that just finished. The ledger lives in the ``--export`` directory
when there is one (it is committed with the results, so a fresh clone's next
call still knows the grid), else in the ``--root`` of the runs.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import fields
from pathlib import Path

from poel_core.errors import ConfigError

from ..launch import LaunchSpec
from .grid import GridRun, completed_in, export_dir

LEDGER = "grid.json"
LOCK = "grid.json.lock"


def read(where: str | Path) -> list[GridRun]:
    """The runs the ledger in ``where`` records (none without one); a damaged ledger is an error, not a reset."""
    path = Path(where) / LEDGER
    if not path.exists():
        return []
    known = {f.name for f in fields(LaunchSpec)}
    try:
        data = json.loads(path.read_text())
        return [GridRun(str(d["label"]), LaunchSpec(**{k: v for k, v in d["spec"].items() if k in known}))
                for d in data]
    except (ValueError, KeyError, TypeError, AttributeError) as err:
        raise ConfigError(f"{path} is not a grid ledger ({type(err).__name__}: {err})",
                          "restore it from git, or move it aside: the next call then starts a new one") from err


@contextmanager
def _locked(where: Path) -> Iterator[None]:
    """Hold ``grid.json.lock`` in ``where`` exclusively: one ledger update at a time.

    Why: two ``poel experiment`` calls on one export (two batches started at
    once, or on two machines sharing the directory) each read the ledger, add
    their runs and write it back; unlocked, the later write drops the other
    call's runs. ``flock`` waits for the holder and dies with its process,
    so a killed call never leaves a stale lock. Where ``fcntl`` does not
    exist (Windows) updates go unlocked.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not on POSIX
        yield
        return
    where.mkdir(parents=True, exist_ok=True)
    with open(where / LOCK, "a") as handle:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)


def record(where: str | Path, runs: Sequence[GridRun]) -> list[GridRun]:
    """Add ``runs`` to the ledger in ``where`` and return all it holds, earlier runs first."""
    path = Path(where) / LEDGER
    with _locked(path.parent):
        merged = {r.spec.logdir: r for r in read(where)}
        for run in runs:
            merged[run.spec.logdir] = run  # a run launched again with other settings: its latest spec
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps([r.to_dict() for r in merged.values()], indent=2))
        tmp.replace(path)  # never a half-written ledger
    return list(merged.values())


def grid_results(ledger: Sequence[GridRun], current: Mapping[str, str | None], export: str | Path | None) -> list[str]:
    """Result directories of the whole grid, in ledger order: the tables' input.

    ``current`` maps this call's run directories to their results (None for
    a run that failed, which is left out). Any other run of the ledger counts
    where it is complete, live or in ``export``, and is read from its export
    when it has one (the directory a session commits), else from its live
    directory.
    """
    out = []
    for run in ledger:
        logdir = run.spec.logdir
        if logdir in current:
            if current[logdir] is not None:
                out.append(str(current[logdir]))
            continue
        if completed_in(run, export) is None:
            continue
        exported = export is not None and (export_dir(run, export) / "run.json").exists()
        out.append(str(export_dir(run, export)) if exported else logdir)
    return out
