"""Atomic, code-free checkpoints.

A checkpoint is a directory ``ckpt_<step>`` holding ``arrays.npz`` (every
numpy array of the state, loaded with ``allow_pickle=False``) and
``state.json`` (everything else, with the arrays' SHA-256). It is written
under a hidden temporary name and renamed into place, so a process killed at
any moment leaves either the complete new checkpoint or none; the previous
ones stay until a newer one is complete. Loading never executes code from
the run directory, and a truncated or tampered file is a clear error that
names the previous good checkpoint.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import PoelError

FORMAT = 1
PREFIX = "ckpt_"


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


def save(root: Path, step: int, state: Mapping[str, Any], keep: int = 2) -> Path:
    """Write ``state`` as ``root/ckpt_<step>`` atomically; keep the newest ``keep`` checkpoints."""
    root.mkdir(parents=True, exist_ok=True)
    for stale in root.glob(".tmp_*"):  # left by a process killed mid-write
        shutil.rmtree(stale, ignore_errors=True)
    skeleton, arrays = pack(dict(state))
    tmp = Path(tempfile.mkdtemp(prefix=".tmp_", dir=root))
    with open(tmp / "arrays.npz", "wb") as f:
        np.savez(f, **arrays)
        f.flush()
        os.fsync(f.fileno())
    meta = {"format": FORMAT, "step": int(step), "arrays_sha256": _sha256(tmp / "arrays.npz"), "state": skeleton}
    with open(tmp / "state.json", "w") as f:
        json.dump(meta, f)
        f.flush()
        os.fsync(f.fileno())
    final = root / f"{PREFIX}{int(step):010d}"
    if final.exists():  # the same step written twice (a resumed run that ended at once)
        shutil.rmtree(final)
    os.rename(tmp, final)
    _fsync_dir(root)
    for old in list_checkpoints(root)[:-keep] if keep > 0 else []:
        shutil.rmtree(old, ignore_errors=True)
    return final


def load(path: Path) -> tuple[int, dict[str, Any]]:
    """Read one checkpoint directory; any damage raises :class:`CheckpointError`."""
    others = [p.name for p in list_checkpoints(path.parent) if p != path]
    hint = (f"delete {path} to resume from {others[-1]}" if others
            else "no other checkpoint exists; start a new run with another --logdir")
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
        raise CheckpointError(f"checkpoint {path} is damaged: {exc}", hint) from None


def load_latest(root: Path) -> tuple[Path, int, dict[str, Any]] | None:
    """The newest checkpoint under ``root`` (None when there is none)."""
    found = list_checkpoints(root)
    if not found:
        return None
    step, state = load(found[-1])
    return found[-1], step, state
