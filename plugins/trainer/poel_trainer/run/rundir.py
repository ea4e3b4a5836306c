"""The run directory: one configuration, its logs, replay chunks, checkpoints and evaluations.

Layout::

    RUN/run.json          simulator, agent, seed and the full configuration (JSON)
    RUN/metrics.jsonl     one JSON object per logged step
    RUN/tb/               TensorBoard event files
    RUN/replay/ep_*/      replay chunks (one per episode, .npy per field)
    RUN/checkpoints/ckpt_*/  arrays.npz + state.json
    RUN/eval/step_*.json  evaluations during training
    RUN/media/step_*/     their goal images, final frames and a few videos (poel_trainer.report.video)
    RUN/complete.json     the completion record: written (atomically) only after the final checkpoint

A directory is never silently reused with another configuration: starting
into one that holds a run needs ``--resume``, and a resume whose
configuration differs is an error that lists every differing key.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from poel_core.errors import ConfigError, PoelError

from .config import differences

RUN_FILE = "run.json"
LOCK_FILE = ".lock"
COMPLETE_FILE = "complete.json"
#: Seconds a writer retries a held lock before it reports the run directory in use.
LOCK_WAIT_S = 1.0


class RunDir:
    """Paths of one run and the checks that protect them."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)

    @property
    def run_file(self) -> Path:
        return self.path / RUN_FILE

    @property
    def metrics(self) -> Path:
        return self.path / "metrics.jsonl"

    @property
    def tb(self) -> Path:
        return self.path / "tb"

    @property
    def replay(self) -> Path:
        return self.path / "replay"

    @property
    def checkpoints(self) -> Path:
        return self.path / "checkpoints"

    @property
    def evals(self) -> Path:
        return self.path / "eval"

    @property
    def complete_file(self) -> Path:
        return self.path / COMPLETE_FILE

    def exists(self) -> bool:
        return self.run_file.exists()

    def completion(self) -> dict[str, Any] | None:
        """The completion record (``step``, ``checkpoint``, ``reason``), or None while the run is not complete.

        Only this record makes a run complete: an evaluation at the final
        step is written before the final checkpoint, so on its own it says
        nothing about whether that checkpoint exists.
        """
        try:
            record = json.loads(self.complete_file.read_text())
        except (OSError, ValueError):
            return None
        return record if isinstance(record, dict) and isinstance(record.get("step"), int) else None

    def mark_complete(self, step: int, checkpoint: str | None, reason: str) -> None:
        """Write the completion record; call only once the checkpoint at ``step`` is on disk."""
        self.write_json(COMPLETE_FILE, {"step": int(step), "checkpoint": checkpoint, "reason": reason})

    def clear_complete(self) -> None:
        """Withdraw the completion record before a resumed run trains on (its old final step is stale)."""
        self.complete_file.unlink(missing_ok=True)

    @contextmanager
    def lock(self) -> Iterator[None]:
        """Hold the directory's exclusive write lock; a second writer fails within a second, naming the holder.

        ``flock`` on ``RUN/.lock``: the kernel releases it when the holding
        process dies, however it dies, so a stale lock never needs clearing.
        The writer retries for :data:`LOCK_WAIT_S` before it gives up, so a
        :meth:`holder` probe (a shared lock held for microseconds) that falls
        on a run's start cannot fail that run. Where ``fcntl`` does not exist
        (Windows) runs go unlocked.
        """
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not on POSIX
            yield
            return
        if self.path.exists() and not self.path.is_dir():
            raise ConfigError(f"--logdir {self.path} is a file, not a directory", "choose another --logdir")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"cannot create run directory {self.path}: {exc.strerror}",
                              "choose a --logdir you can write to") from None
        try:
            fd = os.open(self.path / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise ConfigError(f"cannot write to run directory {self.path}: {exc.strerror}",
                              "choose a --logdir you can write to") from None
        try:
            if not _try_flock(fd, fcntl.LOCK_EX, LOCK_WAIT_S):
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "another process"
                raise ConfigError(f"run directory {self.path} is in use by PID {holder}",
                                  "wait for that run to end (or stop it), or choose another --logdir")
            os.ftruncate(fd, 0)
            os.pwrite(fd, str(os.getpid()).encode(), 0)
            yield
        finally:
            os.close(fd)  # closing the descriptor releases the lock

    def holder(self) -> int | None:
        """The PID of the process writing this run now, or None when no process on this machine holds its lock.

        Why a probe and not the PID in ``.lock`` alone: the file keeps the
        last writer's PID after it ends, and a PID can be reused. The probe
        takes a shared lock without waiting and releases it at once; it fails
        only while a writer holds the exclusive one. A run written from
        another machine (a cluster on a shared file system) is not seen.
        -1: held, by a writer that has not yet written its PID.
        """
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not on POSIX
            return None
        try:
            fd = os.open(self.path / LOCK_FILE, os.O_RDONLY)
        except OSError:
            return None
        try:
            if _try_flock(fd, fcntl.LOCK_SH, 0.0):
                return None
            text = os.pread(fd, 32, 0).decode(errors="replace").strip()
            return int(text) if text.isdigit() else -1
        except OSError:  # a file system without flock (ENOLCK): nothing can be told, nothing is held here
            return None
        finally:
            os.close(fd)  # releases the probe's shared lock, if it got one

    def read(self) -> dict[str, Any]:
        """The recorded run description (``sim``, ``agent``, ``seed``, ``config``)."""
        if not self.exists():
            raise PoelError(f"{self.path} is not a run directory (no {RUN_FILE})", "pass the --logdir of a poel run")
        try:
            return json.loads(self.run_file.read_text())
        except json.JSONDecodeError as exc:
            raise PoelError(f"{self.run_file} is not valid JSON: {exc}", "the run directory was modified") from None

    def prepare(self, meta: Mapping[str, Any], resume: bool, may_change: Sequence[str] = (),
                defaults: Mapping[str, Any] | None = None) -> bool:
        """Create or check the directory for ``meta``; returns True when an existing run continues.

        ``may_change``: dotted keys (e.g. ``config.method.purpose``) a resume
        may change; when one does, run.json is rewritten with ``meta``, so the
        file always describes the run as it continues. ``defaults``: the flat
        dotted defaults of the run's preset (``config.``-prefixed, as in
        ``meta``); a key the recorded run.json lacks is accepted when ``meta``
        gives it that default, because a key added to a preset keeps the old
        behaviour as its default (a run recorded before
        ``agent.explorer.reward_scale`` existed resumes; one resumed with
        ``--set agent.explorer.reward_scale=std`` is refused).
        """
        if resume and not self.exists():
            raise ConfigError(f"--resume: {self.path} holds no run to continue",
                              "check the --logdir, or leave out --resume to start a new run there")
        if self.exists():
            if not resume:
                raise ConfigError(f"run directory {self.path} already holds a run",
                                  "pass --resume to continue it, or choose another --logdir")
            recorded = self.read()
            diffs = differences(recorded, meta)
            added = _added_at_default(recorded, meta, defaults or {})
            fixed = [d for d in diffs
                     if not d.split(":", 1)[0].startswith(tuple(may_change)) and d.split(":", 1)[0] not in added]
            if fixed:
                raise ConfigError(
                    f"run directory {self.path} was made with a different configuration: " + "; ".join(fixed),
                    "resume with the original options, or choose another --logdir",
                )
            if diffs:
                self._write_meta(meta)
            return True
        if self.path.exists() and any(p.name != LOCK_FILE for p in self.path.iterdir()):
            raise ConfigError(f"{self.path} exists and is not a poel run directory", "choose another --logdir")
        self.path.mkdir(parents=True, exist_ok=True)
        self._write_meta(meta)
        return False

    def _write_meta(self, meta: Mapping[str, Any]) -> None:
        tmp = self.run_file.with_suffix(".tmp")
        tmp.write_text(json.dumps(dict(meta), indent=2))
        os.replace(tmp, self.run_file)

    def write_json(self, relative: str, data: Any) -> Path:
        """Atomically write a JSON file inside the run directory."""
        target = self.path / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_suffix(target.suffix + ".tmp")
        with open(tmp, "w") as f:
            f.write(json.dumps(data, indent=2))
            f.flush()
            os.fsync(f.fileno())  # on disk before the rename makes it visible
        os.replace(tmp, target)
        return target


def _added_at_default(recorded: Mapping[str, Any], meta: Mapping[str, Any], defaults: Mapping[str, Any]) -> set[str]:
    """Dotted keys ``meta`` has, the recorded run lacks, and ``meta`` sets to the preset's default."""
    from poel_core.config import flatten

    old, new = flatten(recorded), flatten(meta)
    return {k for k, v in new.items() if k not in old and k in defaults and defaults[k] == v}


def _try_flock(fd: int, kind: int, wait_s: float) -> bool:
    """``flock(fd, kind)`` without blocking, retried every 20 ms for ``wait_s``; True when it was taken."""
    import fcntl

    deadline = time.monotonic() + wait_s
    while True:
        try:
            fcntl.flock(fd, kind | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.02)
