"""Where an unfinished run stands: its step, its recent speed and the time it still needs.

Why: a grid runs for hours, often detached from any terminal, and its
driver only learns of a run when it ends, while each run logs to its own
directory. ``metrics.jsonl`` already holds what a user asks ("how far, how
fast, how long still, is it alive?"): the training loop logs ``perf/wall_s``
(the run's own clock, summed over resumes) on every log row. The speed is
taken over the last ``run.eval_every`` steps, so it counts one evaluation's
cost and the time left does not leave the evaluations out.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

#: Steps the speed is measured over when the run's config gives no evaluation interval.
DEFAULT_WINDOW = 2_500


def run_progress(path: str | Path, target: int, now: float | None = None) -> dict[str, Any] | None:
    """Step, speed, time left and the time of the last log row of the run in ``path`` (None: nothing logged yet).

    ``target`` is the env step the run ends at. ``steps_per_s`` and ``eta_s``
    are None until two log rows lie in the window.
    """
    from ..run.metrics import read

    path = Path(path)
    rows = [r for r in read(path / "metrics.jsonl") if "perf/wall_s" in r]
    if not rows:
        return None
    last = rows[-1]
    step, wall = int(last["step"]), float(last["perf/wall_s"])
    window = _window(path)
    first = next(r for r in rows if int(r["step"]) >= step - window)
    ds, dw = step - int(first["step"]), wall - float(first["perf/wall_s"])
    speed = ds / dw if ds > 0 and dw > 0 else None
    left = max(0, int(target) - step)
    clock = time.time() if now is None else now
    logged_at = float(last.get("time", clock))  # the log row's own time.time()
    return {"step": step, "target": int(target), "wall_s": wall, "steps_per_s": speed,
            "eta_s": left / speed if speed else (0.0 if left == 0 else None),
            "logged_at": logged_at, "since_log_s": max(0.0, clock - logged_at)}


def describe(progress: dict[str, Any] | None) -> str:
    """One line for a listing: ``8,000/100,000 steps, 46.6 steps/s, ~34 min left, last log 12 s ago``."""
    if progress is None:
        return "not started"
    parts = [f"{progress['step']:,}/{progress['target']:,} steps"]
    if progress["steps_per_s"] is not None:
        parts.append(f"{progress['steps_per_s']:.1f} steps/s")
    if progress["eta_s"] is not None and progress["step"] < progress["target"]:
        parts.append(f"~{_duration(progress['eta_s'])} left")
    parts.append(f"last log {_duration(progress['since_log_s'])} ago")
    return ", ".join(parts)


def short(name: str, progress: dict[str, Any] | None) -> str:
    """The compact form for a progress bar: ``poel-blue-s0 8.0k/100k ~34m``."""
    if progress is None:
        return f"{name} starting"
    out = f"{name} {_k(progress['step'])}/{_k(progress['target'])}"
    if progress["eta_s"] is not None and progress["step"] < progress["target"]:
        out += f" ~{_duration(progress['eta_s'], compact=True)}"
    return out


def _window(path: Path) -> int:
    """The run's evaluation interval in env steps (the speed's window), from its run.json."""
    try:
        every = json.loads((path / "run.json").read_text())["config"]["run"].get("eval_every", 0)
    except (OSError, ValueError, KeyError, TypeError):
        return DEFAULT_WINDOW
    return int(every) if every and int(every) > 0 else DEFAULT_WINDOW


def _duration(seconds: float, compact: bool = False) -> str:
    """``12 s``, ``34 min``, ``2 h 05 min`` (compact: ``12s``, ``34m``, ``2h05m``)."""
    s = int(round(seconds))
    sec, mins, hours = ("s", "m", "h") if compact else (" s", " min", " h ")
    if s < 60:
        return f"{s}{sec}"
    if s < 3600:
        return f"{s // 60}{mins}"
    return f"{s // 3600}{hours}{s % 3600 // 60:02d}{mins}"


def _k(n: int) -> str:
    """``8000`` -> ``8.0k``, ``100000`` -> ``100k``, small numbers as they are."""
    if n < 1000:
        return str(n)
    return f"{n / 1000:.1f}k" if n < 10_000 else f"{n // 1000}k"
