"""Episode replay: uint8 images, one chunk per episode, memory-bounded, persisted for resume.

Each finished episode is one chunk: a directory ``ep_<id>`` with one ``.npy``
file per field (arrays of shape (L + 1, ...), the reset observation first),
written under a temporary name and renamed, so a killed run never leaves a
half chunk. With ``on_disk=True`` the chunks are memory-mapped instead of
loaded, so a million 64x64x3 steps (about 12.3 GB) need not fit in RAM.
Sampling draws (B, T) windows uniformly over every valid start in every
stored episode; ``moving`` > 0 draws that fraction of them around steps in
which an object moved instead (see :meth:`Replay.sample`).

Step fields (per step ``t``): the observation keys, ``action`` (the action
that led to observation t, zeros at the reset), ``is_first``, ``explore``
(1 when the explorer or the prefill acted), ``ee_position`` (3,),
``object_positions`` (N, 3) and ``initial_heights`` (N,).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections import OrderedDict
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from poel_core.errors import PoelError

#: An object moved at step t when its centre went further than this (m) from step t - 1.
MOTION_STEP = 0.002


def motion_steps(episode: Mapping[str, np.ndarray]) -> np.ndarray:
    """Steps t (>= 1, not an episode's first) at which some object moved more than ``MOTION_STEP``."""
    pos = episode.get("object_positions")  # (T, N, 3)
    if pos is None or len(pos) < 2 or pos.shape[1] == 0:
        return np.zeros(0, dtype=np.int64)
    step = np.linalg.norm(np.diff(np.asarray(pos), axis=0), axis=-1).max(-1)  # (T - 1,)
    t = np.nonzero(step > MOTION_STEP)[0] + 1
    return t[~np.asarray(episode["is_first"])[t].astype(bool)]


class Replay:
    """Finished episodes plus the one being collected."""

    def __init__(self, directory: Path | None, capacity: int, on_disk: bool = False) -> None:
        self.directory = Path(directory) if directory is not None else None
        self.capacity = int(capacity)
        self.on_disk = on_disk
        self.episodes: OrderedDict[int, dict[str, np.ndarray]] = OrderedDict()
        self.next_id = 0
        self._current: list[Mapping[str, np.ndarray]] = []
        self._motion_cache: dict[int, np.ndarray] = {}  # episode id -> its motion steps
        if self.directory is not None:
            self.directory.mkdir(parents=True, exist_ok=True)

    @classmethod
    def of(cls, episodes: Iterable[Mapping[str, np.ndarray]], capacity: int) -> Replay:
        """An in-memory replay of finished episodes' chunks (tools that train on a finished run's data)."""
        replay = cls(None, capacity)
        for chunk in episodes:
            replay._current = [{k: v[t] for k, v in chunk.items()} for t in range(len(chunk["is_first"]))]
            replay.end_episode()
        return replay

    # ------------------------------------------------------------------ filling
    def add(self, step: Mapping[str, np.ndarray]) -> None:
        """Append one step of the current episode."""
        self._current.append({k: np.asarray(v) for k, v in step.items()})

    def end_episode(self) -> int:
        """Store the current episode as a chunk; returns its id (-1 when it was empty)."""
        if not self._current:
            return -1
        chunk = {k: np.stack([s[k] for s in self._current]) for k in self._current[0]}
        self._current = []
        eid = self.next_id
        self.next_id += 1
        if self.directory is not None:
            self._write(eid, chunk)
            if self.on_disk:
                chunk = self._read(eid)
        self.episodes[eid] = chunk
        while self.num_steps > self.capacity and len(self.episodes) > 1:
            self.episodes.popitem(last=False)  # the file stays until no checkpoint needs it
        return eid

    def discard_current(self) -> None:
        self._current = []

    # ------------------------------------------------------------------ persistence
    def _path(self, eid: int) -> Path:
        assert self.directory is not None
        return self.directory / f"ep_{eid:08d}"

    def _write(self, eid: int, chunk: Mapping[str, np.ndarray]) -> None:
        tmp = Path(tempfile.mkdtemp(prefix=".tmp_", dir=self.directory))
        for k, v in chunk.items():
            with open(tmp / f"{k}.npy", "wb") as f:
                np.save(f, v, allow_pickle=False)
                f.flush()
                os.fsync(f.fileno())
        final = self._path(eid)
        if final.exists():
            shutil.rmtree(final)
        os.rename(tmp, final)

    def _read(self, eid: int) -> dict[str, np.ndarray]:
        path = self._path(eid)
        try:
            return {
                f.stem: np.load(f, mmap_mode="r" if self.on_disk else None, allow_pickle=False)
                for f in sorted(path.glob("*.npy"))
            }
        except (OSError, ValueError) as exc:
            raise PoelError(f"replay chunk {path} is damaged: {exc}", "start a new run with another --logdir") from None

    def state(self) -> dict[str, object]:
        """What a checkpoint records: the ids held and the next id."""
        return {"ids": list(self.episodes), "next_id": self.next_id}

    def restore(self, state: Mapping[str, object], prune: bool = False) -> None:
        """Reload exactly the episodes a checkpoint recorded.

        ``prune=True`` (the run loop, on resume) also deletes chunks written
        after that checkpoint; readers of a live run must leave it False.
        """
        ids = [int(i) for i in state["ids"]]  # type: ignore[union-attr]
        missing = [i for i in ids if not self._path(i).exists()]
        if missing:
            raise PoelError(f"replay chunks {missing[:5]} recorded in the checkpoint are missing",
                            "the run directory was modified; start a new run with another --logdir")
        self.episodes = OrderedDict((i, self._read(i)) for i in ids)
        self._motion_cache = {}  # a pruned id may be written again with other steps
        self.next_id = int(state["next_id"])  # type: ignore[arg-type]
        self._current = []
        if prune:
            self.prune(ids)

    def prune(self, keep: Iterable[int]) -> None:
        """Delete chunk files that neither memory nor ``keep`` (older checkpoints) refer to."""
        if self.directory is None:
            return
        keep = set(keep) | set(self.episodes)
        for path in self.directory.iterdir():
            if path.name.startswith(".tmp_"):
                shutil.rmtree(path, ignore_errors=True)
            elif path.name.startswith("ep_") and int(path.name[3:]) not in keep:
                shutil.rmtree(path, ignore_errors=True)

    # ------------------------------------------------------------------ reading
    @property
    def num_steps(self) -> int:
        return sum(len(e["is_first"]) for e in self.episodes.values())

    @property
    def num_episodes(self) -> int:
        return len(self.episodes)

    def bytes_per_step(self) -> float:
        """Stored bytes per step, over every field."""
        n = self.num_steps
        return sum(v.nbytes for e in self.episodes.values() for v in e.values()) / n if n else 0.0

    def sample(self, batch: int, length: int, rng: np.random.Generator, moving: float = 0.0) -> dict[str, np.ndarray]:
        """``batch`` windows of ``length`` consecutive steps: every field (B, T, ...).

        ``moving`` (``replay.moving``): the fraction of the windows drawn
        around a step in which an object moved (a step chosen uniformly over
        all such steps, the window's start uniformly among those that hold
        it and the step before it). An object moves in a few percent of the
        steps, so a model trained on uniform windows can leave a pushed cube
        where it was at little cost; 0 (the default) draws every window
        uniformly, with the same random numbers as before the option. When no
        object has moved yet, every window is uniform.
        """
        ids = [i for i, e in self.episodes.items() if len(e["is_first"]) >= length]
        eps = [self.episodes[i] for i in ids]
        if not eps:
            raise PoelError(f"no stored episode has {length} steps yet", "raise run.prefill or lower replay.length")
        if not 0.0 <= moving <= 1.0:
            raise PoelError(f"replay.moving must be a fraction in [0, 1], got {moving}", "set replay.moving=0.25, say")
        n_moving = int(round(batch * moving)) if length > 1 else 0
        picks = self._moving_starts(eps, ids, length, n_moving, rng) if n_moving else []
        starts = np.array([len(e["is_first"]) - length + 1 for e in eps])
        flat = rng.integers(0, starts.sum(), size=batch - len(picks))
        which = np.searchsorted(np.cumsum(starts), flat, side="right")
        offset = flat - np.concatenate([[0], np.cumsum(starts)[:-1]])[which]
        picks += list(zip(which.tolist(), offset.tolist(), strict=True))
        keys = eps[0].keys()
        return {k: np.stack([np.asarray(eps[w][k][o:o + length]) for w, o in picks]) for k in keys}

    def _moving_starts(self, eps: list[dict[str, np.ndarray]], ids: list[int], length: int, n: int,
                       rng: np.random.Generator) -> list[tuple[int, int]]:
        """``n`` (episode index, start) pairs of windows that hold a motion step and the step before it."""
        steps = [self._motion(i, e) for i, e in zip(ids, eps, strict=True)]
        counts = np.cumsum([len(s) for s in steps])
        if not counts[-1]:
            return []
        flat = rng.integers(0, counts[-1], size=n)
        which = np.searchsorted(counts, flat, side="right")
        picks = []
        for w, f in zip(which.tolist(), (flat - np.concatenate([[0], counts[:-1]])[which]).tolist(), strict=True):
            t = int(steps[w][f])
            low, high = max(0, t - length + 1), min(t - 1, len(eps[w]["is_first"]) - length)
            picks.append((w, int(rng.integers(low, high + 1))))
        return picks

    def _motion(self, eid: int, episode: Mapping[str, np.ndarray]) -> np.ndarray:
        """Episode ``eid``'s motion steps, computed once (a stored chunk never changes)."""
        if eid not in self._motion_cache:
            if len(self._motion_cache) > len(self.episodes):  # forget evicted episodes
                self._motion_cache = {i: v for i, v in self._motion_cache.items() if i in self.episodes}
            self._motion_cache[eid] = motion_steps(episode)
        return self._motion_cache[eid]

    def sample_frames(self, n: int, rng: np.random.Generator, keys: Iterable[str]) -> dict[str, np.ndarray]:
        """``n`` single steps (fields ``keys``, each (n, ...)), uniformly over stored steps."""
        batch = self.sample(n, 1, rng)
        return {k: batch[k][:, 0] for k in keys}
