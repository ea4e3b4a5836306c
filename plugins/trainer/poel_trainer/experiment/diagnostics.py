"""The measurements a grid's report reads beside each run's evaluations, written when the run finishes.

Why: the question a grid answers is not only which method wins but why
(docs/results.md): how often the purpose labels fire, what the purpose heads
predict in imagination, and how the achiever does from near a cube instead
of from home. Each is one existing command (``poel diagnose``, ``poel
probe``, ``poel eval``, ``poel eval --start``); ``poel experiment --diagnostics`` runs them
on every run as it finishes, while its checkpoint and replay are still
there, and writes their JSON into the run's export, so a grid finished over
several sessions has them for every run without a second pass.

Each command runs in its own process: a failing measurement (an agent
without ``poel probe``, say) is recorded in ``diagnostics.json`` and never
stops the grid.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any


def commands(cubes: Sequence[str], episodes: int = 3) -> dict[str, list[str]]:
    """Export file name -> the command's arguments (after the run directory).

    diagnose, probe, the final checkpoint from home (``eval-final.json``: the goal suite's start, with every
    per-goal field of the current evaluation, such as how far each goal's cube moved) and one from near each cube.
    """
    out = {"diagnose.json": ["diagnose", "--json"], "probe.json": ["probe", "--json"],
           "eval-final.json": ["eval", "--episodes", str(episodes), "--json"]}
    for cube in cubes:
        out[f"eval-start-{cube}.json"] = ["eval", "--episodes", str(episodes), "--start", cube, "--json"]
    return out


def measure(run_dir: str | Path, to: str | Path, cubes: Sequence[str], episodes: int = 3,
            timeout: float = 1800.0) -> dict[str, Any]:
    """Run every measurement on ``run_dir`` and write its JSON into ``to``; returns what was written or failed."""
    to = Path(to)
    to.mkdir(parents=True, exist_ok=True)
    record: dict[str, Any] = {"written": [], "failed": {}}
    for name, args in commands(cubes, episodes).items():
        cmd = [sys.executable, "-m", "poel_core", args[0], str(run_dir), *args[1:]]
        try:
            done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
        except subprocess.TimeoutExpired:
            record["failed"][name] = f"timed out after {timeout:.0f} s"
            continue
        if done.returncode != 0:
            lines = (done.stderr or done.stdout).strip().splitlines()
            record["failed"][name] = lines[-1] if lines else f"exit code {done.returncode}"
            continue
        (to / name).write_text(done.stdout)
        record["written"].append(name)
    (to / "diagnostics.json").write_text(json.dumps(record, indent=2) + "\n")
    return record
