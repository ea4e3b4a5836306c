"""The purpose during a run: ``purpose.json`` with every purpose and the env step it took effect at.

A run's purpose may change on ``poel run --resume --purpose ...``: the new
purpose is interpreted on the scene, and from the resumed step on (always an
episode boundary, where checkpoints are written) the reward terms select
the new objects' columns and episodes start near them. ``purpose.json``
keeps its old top-level fields (``purpose``, ``source``, ``detector``,
``interpreter``, ``detections``, ``interpretation``), which now describe
the purpose in force, so readers of the old file keep working, and adds
``since_step`` and ``history``: one entry per purpose, in order, each with
the step it took effect at. A resume from an earlier checkpoint drops the
entries after that step, as it drops the metrics rows after it.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from poel_core.hookspecs import hookimpl

PURPOSE_FILE = "purpose.json"

#: Config keys that a resume with a new purpose may change (everything else must match run.json).
PURPOSE_KEYS = ("config.method.purpose", "config.method.relevant", "config.method.interpreter",
                "config.method.detector", "config.method.detected")


def entry(record: Mapping[str, Any], step: int) -> dict[str, Any]:
    """The history entry of one purpose record (the dict ``launch`` builds) that took effect at ``step``."""
    interpretation = record.get("interpretation") or {}
    return {"step": int(step), "purpose": record.get("purpose", ""), "source": record.get("source", "text"),
            "detector": record.get("detector", ""), "interpreter": record.get("interpreter", ""),
            "relevant": list(interpretation.get("relevant") or []),
            "rationale": interpretation.get("rationale", "")}


def history(data: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The entries of a ``purpose.json``'s content; a file from before histories is one entry at step 0."""
    if isinstance(data.get("history"), list):
        return [dict(e) for e in data["history"]]
    return [entry(data, 0)] if data else []


def read(run_dir: str | Path) -> dict[str, Any]:
    """A run directory's ``purpose.json`` ({} when it has none)."""
    path = Path(run_dir) / PURPOSE_FILE
    return json.loads(path.read_text()) if path.exists() else {}


def changes(run_dir: str | Path) -> list[dict[str, Any]]:
    """The purpose changes of a run: the history entries after the first (step > 0)."""
    return [e for e in history(read(run_dir))[1:] if e["step"] > 0]


def record_purpose(rundir: Any, record: Mapping[str, Any], step: int) -> dict[str, Any]:
    """Write ``record`` as the purpose in force from ``step`` on; returns the file's new content.

    Entries at or after ``step`` are replaced (the run continues from
    ``step``); a purpose equal to the one in force (same text, same
    objects) adds no entry, so resuming with the same purpose changes
    nothing.
    """
    kept = [e for e in history(read(rundir.path)) if e["step"] < step]
    new = entry(record, step)
    if kept and _same(kept[-1], new):
        since = kept[-1]["step"]
    else:
        kept.append(new)
        since = step
    data = dict(record) | {"since_step": since, "history": kept}
    rundir.write_json(PURPOSE_FILE, data)
    return data


def _same(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    return a["purpose"] == b["purpose"] and list(a["relevant"]) == list(b["relevant"])


class PurposeFile:
    """Run hook: writes ``purpose.json`` at the start of a run, or at the step a resumed run continues from."""

    def __init__(self, record: Mapping[str, Any], log: Any = print) -> None:
        self.record = dict(record)
        self.log = log

    @hookimpl
    def poel_run_start(self, rundir: Any, step: int, resumed: bool) -> None:
        data = record_purpose(rundir, self.record, step if resumed else 0)
        if resumed and len(data["history"]) > 1 and data["since_step"] == step:
            now = data["history"][-1]
            self.log(f"purpose from env step {step} on: {now['purpose']!r} -> {', '.join(now['relevant']) or '-'}")


class PurposeLabels:
    """Run hook: per episode, how often the purpose's ground-truth labels hold for any relevant object.

    ``purpose/proximity`` and ``purpose/lifting`` are the fractions of the
    episode's steps at which the proximity or lifting label (the targets the
    purpose reward heads learn) holds for at least one relevant object: the
    real-world value of the columns the reward terms select, so a purpose
    change shows up in them from the episode it takes effect.
    """

    def __init__(self, relevant: Sequence[str]) -> None:
        self.relevant = list(relevant)
        self.counts = {"proximity": 0, "lifting": 0}
        self.steps = 0

    @hookimpl
    def poel_step_fields(self, info: Mapping[str, Any]) -> dict[str, Any]:
        if info["t"] > 0 and self.relevant:
            labels = info["labels"]
            for kind in self.counts:
                self.counts[kind] += any(labels[n][kind] for n in self.relevant if n in labels)
            self.steps += 1
        return {}

    @hookimpl
    def poel_episode_end(self) -> dict[str, float]:
        out = {f"purpose/{k}": v / self.steps for k, v in self.counts.items()} if self.steps else {}
        self.counts = dict.fromkeys(self.counts, 0)
        self.steps = 0
        return out
