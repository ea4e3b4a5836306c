"""Crash consistency: SIGKILL a run at many random moments, resume it each time, compare it bit for bit with a
run that was never killed.

Each attempt is a forked child (Python starts once, so many kills stay
cheap) that continues the run (``--resume`` once ``run.json`` exists) and
dies by a real ``SIGKILL`` at one of three kinds of moment, drawn at random:

* ``write``: inside the n-th ``fsync`` of the attempt, i.e. with a replay
  chunk, a checkpoint's ``arrays.npz`` or ``state.json``, an evaluation file
  or the completion record half made and not yet renamed into place;
* ``rename``: just after the n-th rename, with a new checkpoint or chunk in
  place but older checkpoints not yet deleted and the replay not pruned;
* ``time``: after a random delay, wherever the run happens to be.

The victim writes what it was about to finish to ``kills.jsonl`` before it
kills itself, so the summary says how many kills hit each kind of file.
Afterwards :func:`poel_trainer.run.resumecheck.differences` must find nothing.

    python -m poel_trainer.run.crashtest --kills 100 --seed 1 --json
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

#: A short run: 20-step episodes, a checkpoint after each, evaluations (one goal) every 100 steps.
OVERRIDES = ('run.eval_goals=["posture_home"]', "run.eval_every=100", "run.checkpoint_every=20",
             "run.log_every=20")


def _file_kind(path: str) -> str:
    for part, kind in (("/checkpoints", "checkpoint"), ("/replay/", "replay"), ("/eval/", "evaluation"),
                       ("complete.json", "completion record"), ("metrics", "metrics"), ("/tb/", "tensorboard")):
        if part in path:
            return kind
    return "other"


def _die_at(kind: str, n: int, log: Path) -> None:
    """In the child: SIGKILL this process inside its n-th fsync (``write``) or after its n-th rename."""
    count = [0]

    def note(what: str) -> None:
        with open(log, "a") as f:
            f.write(json.dumps({"kind": kind, "file": _file_kind(what), "path": what}) + "\n")
        os.kill(os.getpid(), signal.SIGKILL)

    if kind == "write":
        fsync = os.fsync

        def dying_fsync(fd: int) -> None:
            count[0] += 1
            if count[0] == n:
                note(os.readlink(f"/proc/self/fd/{fd}"))
            fsync(fd)

        os.fsync = dying_fsync
    elif kind == "rename":
        for name in ("rename", "replace"):
            original = getattr(os, name)

            def dying(src: Any, dst: Any, _original: Any = original, **kw: Any) -> None:
                _original(src, dst, **kw)
                count[0] += 1
                if count[0] == n:
                    note(str(dst))

            setattr(os, name, dying)


def _attempt(options: dict[str, Any], kill: tuple[str, float] | None, log: Path, errors: Path) -> str:
    """One forked attempt; returns ``finished``, ``killed`` or ``failed``."""
    from .loop import RunOptions, run

    pid = os.fork()
    if pid == 0:  # the child: quiet, maybe rigged to die, then the run
        code = 1
        try:
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, 1)
            os.dup2(null, 2)
            if kill is not None and kill[0] != "time":
                _die_at(kill[0], int(kill[1]), log)
            resume = (Path(options["logdir"]) / "run.json").exists()
            run(RunOptions(**options, resume=resume))
            code = 0
        except BaseException:
            with open(errors, "a") as f:
                f.write(traceback.format_exc())
        finally:
            os._exit(code)
    if kill is not None and kill[0] == "time":
        deadline = time.time() + kill[1]
        while time.time() < deadline:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                return "finished" if os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0 else "failed"
            time.sleep(0.005)
        root = Path(options["logdir"]) / "checkpoints"
        newest = max((p.name for p in root.glob("ckpt_*")), default="none") if root.exists() else "none"
        with open(log, "a") as f:
            f.write(json.dumps({"kind": "time", "file": "any", "path": f"after {kill[1]:.3f} s, last {newest}"})
                    + "\n")
        os.kill(pid, signal.SIGKILL)
    _, status = os.waitpid(pid, 0)
    if os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL:
        return "killed"
    return "finished" if os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0 else "failed"


def crash_test(kills: int = 24, seed: int = 0, steps: int = 600, agent: str = "random", preset: str = "smoke",
               sim: str = "pybullet", overrides: Sequence[str] = OVERRIDES, workdir: Path | None = None,
               max_attempts: int | None = None) -> dict[str, Any]:
    """Kill a run ``kills`` times (at most), finish it, and compare it with an unkilled one; returns the summary."""
    from poel_core.registry import get_registry

    from .resumecheck import differences

    get_registry()  # plugins imported once, before the forks, so each attempt starts in milliseconds
    get_registry().get("agent", agent)
    work = Path(workdir or tempfile.mkdtemp(prefix="poel-crashtest-"))
    work.mkdir(parents=True, exist_ok=True)
    log, errors = work / "kills.jsonl", work / "errors.txt"
    common = {"sim": sim, "agent": agent, "preset": preset, "steps": steps, "overrides": tuple(overrides),
              "progress": False, "seed": 0}
    t0 = time.time()
    if _attempt(common | {"logdir": str(work / "reference")}, None, log, errors) != "finished":
        raise RuntimeError(f"the reference run failed: {errors.read_text()[-2000:]}")
    duration = time.time() - t0
    rng = np.random.default_rng(seed)
    crashed = common | {"logdir": str(work / "crashed")}
    outcomes: Counter[str] = Counter()
    attempts, failure = 0, None
    while outcomes["killed"] < kills and attempts < (max_attempts or 4 * kills):
        attempts += 1
        kind = str(rng.choice(["write", "rename", "time"], p=[0.5, 0.2, 0.3]))
        arg = {"write": lambda: int(rng.integers(1, 30)), "rename": lambda: int(rng.integers(1, 6)),
               "time": lambda: float(rng.uniform(0.0, duration / 6))}[kind]()
        outcome = _attempt(crashed, (kind, arg), log, errors)
        outcomes[outcome] += 1
        if outcome == "failed":  # a resume that cannot continue the run: the finding itself
            failure = f"a resume failed after {outcomes['killed']} kills: {errors.read_text()[-3000:]}"
            break
        if outcome == "finished":
            break
    if failure is None and outcomes["finished"] == 0 and _attempt(crashed, None, log, errors) != "finished":
        failure = f"the final resume failed: {errors.read_text()[-3000:]}"
    records = [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []
    diffs = [] if failure else differences(work / "reference", work / "crashed")
    return {"kills": outcomes["killed"], "attempts": attempts, "seed": seed, "steps": steps, "agent": agent,
            "preset": preset, "overrides": list(overrides),
            "kills_by_moment": dict(Counter(r["kind"] for r in records)),
            "kills_by_file": dict(Counter(r["file"] for r in records if r["kind"] != "time")),
            "failure": failure, "identical": failure is None and not diffs,
            "differences": [f"{w}: {d:.3g}" for w, d in diffs[:20]],
            "reference_s": round(duration, 2), "total_s": round(time.time() - t0, 2), "workdir": str(work)}


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m poel_trainer.run.crashtest", description=__doc__.split("\n\n")[0])
    p.add_argument("--kills", type=int, default=24)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=600)
    p.add_argument("--agent", default="random")
    p.add_argument("--config", default="smoke")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="more config overrides")
    p.add_argument("--workdir", default=None)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    summary = crash_test(args.kills, args.seed, args.steps, args.agent, args.config,
                         overrides=(*OVERRIDES, *args.set), workdir=Path(args.workdir) if args.workdir else None)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{summary['kills']} SIGKILLs ({summary['kills_by_moment']}; writes hit {summary['kills_by_file']}), "
              f"resumed each time: {'bit-identical' if summary['identical'] else 'DIFFERS'} to the unkilled run "
              f"({summary['total_s']} s)")
        for d in summary["differences"]:
            print("  " + d)
        if summary["failure"]:
            print(summary["failure"])
    return 0 if summary["identical"] else 1


if __name__ == "__main__":
    sys.exit(main())
