"""``poel model-fit RUN``: can a world model learn a cube's push from this run's data? Measured offline.

``poel probe``'s ``cube_motion`` shows that after 100,000 steps no method's
world model predicts a pushed cube's move (5-9% of it, open loop). Whether
a change to the model or to its training data fixes that is a question
about the model alone, and a whole grid run per answer is hours. This
command trains a fresh world model (the run's configuration, with
``--set`` overrides such as ``replay.moving=0.25`` or
``agent.model.object_scale=30``) on the run's stored episodes but the last
``holdout`` share, for ``updates`` world-model steps exactly as the agent
takes them (:meth:`LexaAgent.train_model`), and measures ``cube_motion``
and the reconstruction loss on the held-out episodes as it goes. Two fits
of one run that differ in one override differ only in that: same data,
same seed, same number of steps.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

#: Share of the run's episodes (the latest) held out for the measurements.
HOLDOUT = 0.1


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("run", help="a run directory with its replay on disk (state observations)")
    p.add_argument("--updates", type=int, default=4000, help="world-model steps (default: 4000)")
    p.add_argument("--every", type=int, default=1000, help="measure every this many steps (default: 1000)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="config override for the fresh model, e.g. replay.moving=0.25")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1, help="torch threads (default: 1)")
    p.add_argument("--json", action="store_true")


def fit(run_dir: str | Path, updates: int = 4000, overrides: list[str] | tuple[str, ...] = (), every: int = 1000,
        seed: int = 0, threads: int = 1, holdout: float = HOLDOUT, progress: bool = False) -> dict[str, Any]:
    """Train a fresh model on the run's episodes; rows of held-out measurements every ``every`` steps."""
    import torch
    from poel_trainer.run.config import validate, with_added_keys
    from poel_trainer.run.loop import make_agent, make_env
    from poel_trainer.run.replay import Replay
    from poel_trainer.run.rundir import RunDir

    from poel_core.agent import EnvSpec
    from poel_core.config import apply_overrides
    from poel_core.errors import ConfigError
    from poel_core.task import DEFAULT_TASK

    from .cube_motion import cube_motion, tensors
    from .probe import EE, _cube_position, _episodes
    from .recon_parts import recon_parts

    run = Path(run_dir)
    meta = RunDir(run).read()
    cfg = apply_overrides(with_added_keys(meta["agent"], meta["config"]), list(overrides))
    cfg["agent"]["threads"] = int(threads)
    validate(cfg)
    if cfg["env"]["obs_mode"] != "state":
        raise ConfigError(f"{run} observes {cfg['env']['obs_mode']}", "fit on a run with env.obs_mode=state")
    if updates < 1 or every < 1:
        raise ConfigError("--updates and --every must be at least 1", "use --updates 4000 --every 1000, say")
    eps = _episodes(run, 10**9)
    cut = int(round(len(eps) * (1.0 - holdout)))
    if cut < 1 or cut >= len(eps):
        raise ConfigError(f"{run} holds {len(eps)} episodes: too few to hold {holdout:.0%} out",
                          "fit on a run with more stored episodes")
    env = make_env(meta["sim"], cfg, task=meta.get("task") or DEFAULT_TASK)
    try:
        agent = make_agent(meta["agent"], EnvSpec.from_env(env), cfg, "cpu", seed)
    finally:
        env.close()
    replay = Replay.of(eps[:cut], cfg["replay"]["capacity"])
    test = eps[cut:]
    length, batch, moving = int(cfg["replay"]["length"]), int(cfg["replay"]["batch"]), float(cfg["replay"]["moving"])
    rng = np.random.default_rng(seed)
    held = tensors(_uniform(test, 64, length, np.random.default_rng(seed + 1)))
    rows, losses, start = [], [], time.perf_counter()
    for step in range(1, updates + 1):
        data = replay.sample(batch, length, rng, moving=moving)
        metrics, _, _ = agent.train_model({k: torch.as_tensor(v) if v.dtype == bool else torch.as_tensor(v).float()
                                           for k, v in data.items()})
        losses.append(metrics["wm/recon"])
        if step % every == 0 or step == updates:
            torch.manual_seed(seed)  # the posterior is a sample: the same seed, comparable rows
            with torch.no_grad():
                _, _, _, m = agent.wm.loss(held)
            row = {"updates": step, "train_recon": float(np.mean(losses[-every:])),
                   "heldout_recon": float(m["wm/recon"]), "wall_s": time.perf_counter() - start}
            row |= {f"cube_{k}": v for k, v in cube_motion(agent, test, length, _cube_position, EE).items()}
            row |= {f"heldout_{k}": v for k, v in recon_parts(agent.wm, held).items()}  # after: same draws above
            rows.append(row)
            if progress:
                print(json.dumps(row), flush=True)
    return {"run": str(run), "overrides": list(overrides), "updates": updates, "seed": seed, "threads": threads,
            "train_episodes": cut, "heldout_episodes": len(test), "moving": moving, "rows": rows}


def _uniform(eps: list[dict[str, np.ndarray]], n: int, length: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """n windows (n, T, ...) drawn uniformly over the episodes' starts."""
    from .probe import _windows

    return _windows(eps, n, length, rng)


def _table(res: dict[str, Any]) -> str:
    lines = [f"model-fit {res['run']}  overrides: {' '.join(res['overrides']) or '(none)'}  "
             f"train/held-out episodes {res['train_episodes']}/{res['heldout_episodes']}",
             "updates  recon train/held-out  moved m  posterior m  open-loop m  fraction  still m  arm err"]
    nan = float("nan")
    for r in res["rows"]:
        cube = [r.get(f"cube_{k}", nan) for k in ("moved_m", "posterior_error_m", "open_loop_error_m",
                                                 "fraction_of_move", "still_posterior_error_m")]
        lines.append(f"{r['updates']:>7}  {r['train_recon']:>8.2f} / {r['heldout_recon']:<8.2f}  {cube[0]:>7.3f}  "
                     f"{cube[1]:>11.3f}  {cube[2]:>11.3f}  {cube[3]:>8.2f}  {cube[4]:>7.3f}  "
                     f"{r.get('heldout_arm_error', nan):>5.3f}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    res = fit(args.run, args.updates, args.set, args.every, args.seed, args.threads, progress=not args.json)
    print(json.dumps(res, indent=2) if args.json else _table(res))
    return 0
