"""Atomic, code-free checkpoints.

A checkpoint is a directory ``ckpt_<step>`` holding ``arrays.npz`` (every
numpy array of the state, loaded with ``allow_pickle=False``) and
``state.json`` (everything else, with the arrays' SHA-256). It is written
under a hidden temporary name and renamed into place, so a process killed at
any moment leaves either the complete new checkpoint or none; the previous
ones stay until a newer one is complete. Loading never executes code from
the run directory, and a truncated or tampered file is a clear error that
names the newest intact checkpoint (one that verifies), or says none is.
A write that fails (a full disk) removes its temporary directory and leaves
every older checkpoint as it was.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import tempfile
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from poel_core.errors import PoelError

FORMAT = 1
PREFIX = "ckpt_"
#: What a run-loop checkpoint holds (see :func:`restore`).
RUN_KEYS = ("agent", "replay", "rng", "counters")


class CheckpointError(PoelError):
    """A checkpoint that cannot be read back as written."""


# ------------------------------------------------------------------ nested state <-> (json, arrays)
def pack(obj: Any, arrays: dict[str, np.ndarray] | None = None) -> tuple[Any, dict[str, np.ndarray]]:
    """Split a nested structure into a JSON skeleton and a flat dict of arrays."""
    arrays = {} if arrays is None else arrays
    if isinstance(obj, np.ndarray):
        key = f"a{len(arrays)}"
        arrays[key] = obj
        return {"__array__": key}, arrays
    if isinstance(obj, np.generic):
        return obj.item(), arrays
    if isinstance(obj, Mapping):
        if all(isinstance(k, str) and not k.startswith("__") for k in obj):
            return {k: pack(v, arrays)[0] for k, v in obj.items()}, arrays
        return {"__items__": [[k, pack(v, arrays)[0]] for k, v in obj.items()]}, arrays
    if isinstance(obj, (list, tuple)):
        return [pack(v, arrays)[0] for v in obj], arrays
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj, arrays
    raise TypeError(f"cannot checkpoint a {type(obj).__name__}; convert it to arrays and JSON values")


def unpack(skeleton: Any, arrays: Mapping[str, np.ndarray]) -> Any:
    """Inverse of :func:`pack`."""
    if isinstance(skeleton, dict):
        if set(skeleton) == {"__array__"}:
            return arrays[skeleton["__array__"]]
        if set(skeleton) == {"__items__"}:
            return {k: unpack(v, arrays) for k, v in skeleton["__items__"]}
        return {k: unpack(v, arrays) for k, v in skeleton.items()}
    if isinstance(skeleton, list):
        return [unpack(v, arrays) for v in skeleton]
    return skeleton


# ------------------------------------------------------------------ files
def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def list_checkpoints(root: Path) -> list[Path]:
    """Complete checkpoints under ``root``, oldest first (temporary ones are ignored)."""
    if not root.exists():
        return []
    return sorted(p for p in root.iterdir() if p.is_dir() and p.name.startswith(PREFIX))


def save(root: Path, step: int, state: Mapping[str, Any], keep: int = 2, keep_every: int = 0) -> Path:
    """Write ``state`` as ``root/ckpt_<step>`` atomically; keep the newest ``keep`` checkpoints.

    ``keep_every`` > 0 also keeps every checkpoint whose step is a multiple of
    it (``run.keep_every``), so a run's agent can be measured at several points
    of its training afterwards (``poel probe --checkpoint``, ``poel eval``).
    """
    root.mkdir(parents=True, exist_ok=True)
    for stale in root.glob(".tmp_*"):  # left by a process killed mid-write
        shutil.rmtree(stale, ignore_errors=True)
    skeleton, arrays = pack(dict(state))
    tmp = Path(tempfile.mkdtemp(prefix=".tmp_", dir=root))
    try:
        with open(tmp / "arrays.npz", "wb") as f:
            _write_arrays(f, arrays)
            f.flush()
            os.fsync(f.fileno())
        meta = {"format": FORMAT, "step": int(step), "arrays_sha256": _sha256(tmp / "arrays.npz"), "state": skeleton}
        with open(tmp / "state.json", "w") as f:
            json.dump(meta, f)
            f.flush()
            os.fsync(f.fileno())
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)  # free what the half-written checkpoint took
        intact = [p.name for p in list_checkpoints(root)]
        kept = f"older checkpoints are intact ({', '.join(intact)})" if intact else "no checkpoint was written yet"
        what = "the disk is full" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else exc.strerror or str(exc)
        raise CheckpointError(f"cannot write the checkpoint at env step {step} in {root}: {what}; {kept}",
                              "free space (or fix the directory), then continue with --resume") from None
    final = root / f"{PREFIX}{int(step):010d}"
    if final.exists():  # the same step written twice (a resumed run that ended at once)
        shutil.rmtree(final)
    os.rename(tmp, final)
    _fsync_dir(root)
    for old in list_checkpoints(root)[:-keep] if keep > 0 else []:
        if keep_every > 0 and int(old.name[len(PREFIX):]) % keep_every == 0:
            continue
        shutil.rmtree(old, ignore_errors=True)
    return final


def _write_arrays(f: Any, arrays: Mapping[str, np.ndarray]) -> None:
    """The one place that writes array bytes (a test makes it fail as a full disk would)."""
    np.savez(f, **arrays)


def intact_hint(path: Path) -> str:
    """How to get past a bad checkpoint ``path``: name the newest other one that verifies, or say none does."""
    for other in reversed([p for p in list_checkpoints(path.parent) if p != path]):
        try:
            _read(other)
        except CheckpointError:
            continue
        return f"delete {path} to resume from {other.name}"
    return "no intact checkpoint is left; start a new run with another --logdir"


def load(path: Path) -> tuple[int, dict[str, Any]]:
    """Read one checkpoint directory; any damage raises :class:`CheckpointError` with :func:`intact_hint`."""
    try:
        return _read(path)
    except CheckpointError as exc:
        raise CheckpointError(exc.message, intact_hint(path)) from None


def _read(path: Path) -> tuple[int, dict[str, Any]]:
    try:
        meta = json.loads((path / "state.json").read_text())
        if meta.get("format") != FORMAT:
            raise ValueError(f"format {meta.get('format')!r}, expected {FORMAT}")
        digest = _sha256(path / "arrays.npz")
        if digest != meta["arrays_sha256"]:
            raise ValueError("arrays.npz does not match its recorded SHA-256 (truncated or modified)")
        with np.load(path / "arrays.npz", allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        return int(meta["step"]), unpack(meta["state"], arrays)
    except (OSError, ValueError, KeyError, TypeError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
        raise CheckpointError(f"checkpoint {path} is damaged: {exc}") from None


def _one_line(exc: BaseException, limit: int = 200) -> str:
    text = "; ".join(line.strip() for line in str(exc).splitlines() if line.strip())
    return text if len(text) <= limit else text[:limit] + " ..."


def restore(path: Path, state: Mapping[str, Any], load_agent: Callable[[Any], None],
            restore_rest: Callable[[Mapping[str, Any]], None]) -> None:
    """Load a run checkpoint's ``state`` through ``load_agent`` and ``restore_rest``, as one-line errors.

    A state file without one of :data:`RUN_KEYS`, or one whose arrays do not
    fit this run's agent (a checkpoint of another configuration copied in:
    a size mismatch), is a :class:`CheckpointError` that names the newest
    intact checkpoint, instead of a traceback from deep inside the agent.
    """
    missing = [k for k in RUN_KEYS if k not in state]
    if missing:
        raise CheckpointError(f"checkpoint {path} has no {', '.join(repr(k) for k in missing)} in its state.json",
                              intact_hint(path))
    try:
        load_agent(state["agent"])
    except (RuntimeError, KeyError, ValueError, TypeError, IndexError, AttributeError) as exc:
        raise CheckpointError(f"checkpoint {path} does not fit this run's agent ({type(exc).__name__}: "
                              f"{_one_line(exc)}); it was written by another configuration",
                              f"copy back this run's own checkpoint, or {intact_hint(path)}") from None
    try:
        restore_rest(state)
    except (KeyError, ValueError, TypeError) as exc:
        raise CheckpointError(f"checkpoint {path} holds a malformed run state ({type(exc).__name__}: "
                              f"{_one_line(exc)})", intact_hint(path)) from None


def load_latest(root: Path) -> tuple[Path, int, dict[str, Any]] | None:
    """The newest checkpoint under ``root`` (None when there is none)."""
    found = list_checkpoints(root)
    if not found:
        return None
    step, state = load(found[-1])
    return found[-1], step, state


def require_latest(run: Path) -> tuple[Path, int, dict[str, Any]]:
    """The newest checkpoint of the run directory ``run``, or the one-line error every command gives."""
    found = load_latest(Path(run) / "checkpoints")
    if found is None:
        raise PoelError(f"{run} has no checkpoint yet", "let the run reach run.checkpoint_every steps")
    return found
