"""``poel bench agent``: how fast LEXA updates and imagines, how fast a run goes, what memory it takes.

Numbers: world-model update time, full update time (world model, ensemble,
explorer, achiever, distance net) and its count of ATen operations (the
load-independent measure of a dispatch-bound update), imagined steps per second, env steps per
second of a whole run (env step + acting + the update share of every
``run.train_every`` steps), peak memory and replay bytes per stored step
(measured on a real episode, with the projection to one million steps).

``--compare`` also times the reference path (``agent.fast=false``: plain
eager PyTorch, the ensemble one head at a time, per-parameter optimizers,
gradients filling the frozen modules' weights, the explorer and the achiever
imagined one after the other, convs in the default layout) on the same batch,
and a short whole run of the real training loop with each path. Both paths
compute the same losses (checked and reported), so the speed-up changes
nothing learned.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import resource
import statistics
import time
from collections.abc import Callable
from typing import Any


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", default="paper", help="preset (default: paper)")
    p.add_argument("--sim", default="pybullet", help="simulator for env-step timing (default: pybullet)")
    p.add_argument("--batch", type=int, default=None, help="batch size B (default: the preset's replay.batch)")
    p.add_argument("--length", type=int, default=None, help="sequence length T (default: the preset's replay.length)")
    p.add_argument("--repeats", type=int, default=3, help="timed updates per measurement (default: 3)")
    p.add_argument("--compare", action="store_true",
                   help="also time the reference path (agent.fast=false), update and whole run, and check equal losses")
    p.add_argument("--run-steps", type=int, default=1000,
                   help="env steps after prefill of each short whole run with --compare (default: 1000)")
    p.add_argument("--reference-set", action="append", default=[], metavar="KEY=VALUE",
                   help="extra overrides of the reference path's whole run only, e.g. an older schedule "
                        "(run.train_every=5 with replay.batch=16)")
    p.add_argument("--precision", default=None, help="auto, fp32 or bf16 (default: the preset's)")
    p.add_argument("--device", default="cpu")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--profile", action="store_true",
                   help="also profile the fast path's update: operations by self time, the matrix products' "
                        "share and GFLOP/s against one large product on this CPU")
    p.add_argument("--json", action="store_true")


def _median_time(fn: Callable[[], Any], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def _batch(spec: Any, b: int, t: int, device: str) -> dict[str, Any]:
    import torch

    g = torch.Generator().manual_seed(0)
    out = {"action": torch.rand(b, t, spec.action_dim, generator=g) * 2 - 1,
           "is_first": torch.zeros(b, t, dtype=torch.bool), "proprio": torch.randn(b, t, 8, generator=g)}
    out["is_first"][:, 0] = True
    if spec.obs_mode == "pixels":
        out["image"] = torch.randint(0, 256, (b, t, 64, 64, 3), dtype=torch.uint8, generator=g)
    else:
        out["objects"] = torch.randn(b, t, len(spec.object_names), 7, generator=g)
    return {k: v.to(device) for k, v in out.items()}


def _env_timing(sim: str, cfg: dict[str, Any], agent: Any, steps: int = 30) -> tuple[float, float, float]:
    """Seconds per env step and per act call, and replay bytes per stored step, on the real simulator."""
    import numpy as np
    from poel_trainer.run.loop import _record, make_env
    from poel_trainer.run.replay import Replay

    env = make_env(sim, cfg)
    try:
        obs, info = env.reset(seed=0)
        names = [c.name for c in env.scene.cubes]
        replay = Replay(None, 10**9)
        heights = env.initial_heights
        replay.add(_record(obs, np.zeros(5, np.float32), info, True, True, names, heights))
        t_env = t_act = 0.0
        state = None
        for _ in range(steps):
            t = time.perf_counter()
            action, state = agent.act(obs, state, "explore")
            t_act += time.perf_counter() - t
            t = time.perf_counter()
            obs, _, _, _, info = env.step(action)
            t_env += time.perf_counter() - t
            replay.add(_record(obs, action, info, False, True, names, heights))
        replay.end_episode()
        return t_env / steps, t_act / steps, replay.bytes_per_step()
    finally:
        env.close()


def _eval_timing(sim: str, cfg: dict[str, Any], agent: Any, goals: int = 2) -> float:
    """Seconds per goal of the goal evaluation (goal observation + one episode from home)."""
    from poel_task_tabletop.goals import goal_suite
    from poel_trainer.run.evaluate import goal_observation, run_goal_episode
    from poel_trainer.run.loop import make_env

    env = make_env(sim, cfg)
    try:
        t = time.perf_counter()
        for i, goal in enumerate(goal_suite(env.scene)[:goals]):
            run_goal_episode(env, agent, goal, goal_observation(env, goal), seed=i)
        return (time.perf_counter() - t) / goals
    finally:
        env.close()


def whole_run(sim: str, preset: str, overrides: list[str], steps: int) -> dict[str, float]:
    """Env steps per second of the real training loop after prefill (``steps`` of them, no evaluation).

    The rate is taken from the run's own ``perf/env_steps_per_s`` log rows,
    weighted by their length, skipping the first row after prefill (the
    pretraining updates); the final evaluation is not part of it.
    """
    import tempfile

    from poel_trainer.run.config import resolve_config
    from poel_trainer.run.loop import RunOptions, run

    cfg = resolve_config("lexa", preset, overrides)
    prefill, log_every = int(cfg["run"]["prefill"]), max(steps // 8, 1)
    total = prefill + steps
    extra = [f"run.log_every={log_every}", "run.eval_every=0", 'run.eval_goals=["posture_home"]',
             f"run.checkpoint_every={total}", f"run.steps={total}"]
    with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(io.StringIO()):  # stdout: the JSON
        t = time.perf_counter()
        run(RunOptions(sim=sim, agent="lexa", preset=preset, steps=total, logdir=tmp, progress=False,
                       overrides=list(overrides) + extra))
        wall = time.perf_counter() - t
        rows = [json.loads(line) for line in open(f"{tmp}/metrics.jsonl")]
    timed = [r for r in rows if "perf/env_steps_per_s" in r and r["step"] > prefill + log_every]
    last, seconds = prefill + log_every, 0.0
    for r in timed:
        seconds += (r["step"] - last) / r["perf/env_steps_per_s"]
        last = r["step"]
    return {"run_env_steps_per_s": (last - prefill - log_every) / seconds if seconds else 0.0, "run_wall_s": wall}


def measure(args: argparse.Namespace) -> dict[str, Any]:
    import torch
    from poel_trainer.run.config import resolve_config

    from poel_core.agent import EnvSpec
    from poel_core.reward import RewardContext

    from .agent import LexaAgent
    from .memory import keep_freed_memory
    from .op_count import count_ops

    preset = resolve_config("lexa", args.config, args.set)
    args.batch = args.batch or int(preset["replay"]["batch"])
    args.length = args.length or int(preset["replay"]["length"])
    overrides = list(args.set) + [f"replay.batch={args.batch}", f"replay.length={args.length}"]
    if args.precision:
        overrides.append(f"agent.precision={args.precision}")
    cfg = resolve_config("lexa", args.config, overrides)
    keep_memory = bool(cfg["agent"].get("keep_freed_memory", True))
    cfg["agent"]["keep_freed_memory"] = False  # applied below, after the naive reference ran without it
    mode = cfg["env"]["obs_mode"]
    obs = {"pixels": {"image": ((64, 64, 3), "uint8"), "proprio": ((8,), "float32")},
           "state": {"proprio": ((8,), "float32"), "objects": ((3, 7), "float32")}}[mode]
    spec = EnvSpec(mode, obs, 5, cfg["env"]["episode_length"], ("red_cube", "green_cube", "blue_cube"))
    agent = LexaAgent(spec, cfg, device=args.device, seed=0)
    batch = _batch(spec, args.batch, args.length, args.device)
    ctx = RewardContext(object_names=spec.object_names)
    state0 = agent.state_dict()
    sync = torch.cuda.synchronize if args.device.startswith("cuda") else (lambda: None)

    def full() -> dict[str, float]:
        out = agent.update_on(batch, ctx)
        sync()
        return out

    def wm_only() -> None:
        loss, *_ = agent.wm.loss(batch)
        agent.wm_opt.zero_grad(set_to_none=True)
        loss.backward()
        agent.wm_opt.step()
        sync()

    def imagine() -> None:
        with torch.no_grad():
            _, post, _, _ = agent.wm.loss(batch)
            start = {k: v.reshape(-1, v.shape[-1]) for k, v in post.items()}
            t = time.perf_counter()
            agent.explorer.imagine(agent.wm.rssm, start, None)
            sync()
            imagine.seconds = time.perf_counter() - t  # type: ignore[attr-defined]
            imagine.steps = start["deter"].shape[0] * agent.explorer.horizon  # type: ignore[attr-defined]

    result: dict[str, Any] = {"config": args.config, "obs_mode": mode, "batch": [args.batch, args.length],
                              "device": args.device, "precision": agent.precision,
                              "threads": torch.get_num_threads(),
                              "parameters": {"world_model": sum(p.numel() for p in agent.wm.parameters()),
                                             "total": _count(agent)}}
    if args.compare:  # first, before the allocator is tuned: the reference is plain PyTorch
        precision = agent.precision
        agent.precision = "fp32"
        agent.set_fast(False)
        naive = full()
        result["reference_full_update_s"] = _median_time(full, args.repeats)
        result["reference_full_update_ops"] = count_ops(full)[0]
        agent.precision = precision
    result["keep_freed_memory"] = keep_memory and args.device == "cpu" and keep_freed_memory()
    agent.set_fast(True)
    agent.load_state_dict(state0)
    full()  # warm-up
    result["wm_update_s"] = _median_time(wm_only, args.repeats)
    agent.load_state_dict(state0)
    result["full_update_s"] = _median_time(full, args.repeats)
    result["full_update_ops"] = count_ops(full)[0]  # ATen ops per update, forward and backward: load-independent
    if args.profile:
        from .update_profile import profile_update

        result |= profile_update(full)
    imagine()
    result["imagined_steps_per_s"] = imagine.steps / imagine.seconds  # type: ignore[attr-defined]
    if args.compare:
        agent.precision = "fp32"
        agent.load_state_dict(state0)
        same = full()  # the fast path in fp32: the same function as the naive one
        agent.precision = precision
        agent.load_state_dict(state0)
        fast = full()
        result["speedup"] = result["reference_full_update_s"] / result["full_update_s"]
        result["fp32_fast_vs_reference_max_rel_diff"] = _max_rel(same, naive)
        result[f"{precision}_vs_fp32_rel_diff"] = {k: round(v, 5) for k, v in _rel(fast, naive).items()
                                                   if "grad" not in k}
    t_env, t_act, bytes_per_step = _env_timing(args.sim, cfg, agent)
    every = cfg["run"]["train_every"]
    result["sim"] = args.sim
    result["train_every"] = every
    result["env_step_s"] = t_env
    result["act_s"] = t_act
    result["eval_s_per_goal"] = _eval_timing(args.sim, cfg, agent)
    result["projected_env_steps_per_s"] = 1.0 / (t_env + t_act + result["full_update_s"] / every)
    if args.compare and mode == "state":  # a whole run of the paper preset is minutes per path
        base = list(args.set) + [f"replay.batch={args.batch}", f"replay.length={args.length}"]
        ref = whole_run(args.sim, args.config, base + ["agent.fast=false"] + list(args.reference_set),
                        args.run_steps)
        new = whole_run(args.sim, args.config, base + ["agent.fast=true"], args.run_steps)
        result["reference_run_overrides"] = ["agent.fast=false"] + list(args.reference_set)
        result["reference_run_env_steps_per_s"] = ref["run_env_steps_per_s"]
        result["run_env_steps_per_s"] = new["run_env_steps_per_s"]
        result["run_speedup"] = new["run_env_steps_per_s"] / max(ref["run_env_steps_per_s"], 1e-9)
        # how much of the bare env speed the training loop keeps
        result["run_fraction_of_env_speed"] = new["run_env_steps_per_s"] * t_env
        result["reference_run_fraction_of_env_speed"] = ref["run_env_steps_per_s"] * t_env
    result["replay_bytes_per_step"] = bytes_per_step
    result["replay_gb_per_million_steps"] = bytes_per_step * 1e6 / 1e9
    result["peak_memory_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    if args.device.startswith("cuda"):
        result["peak_gpu_memory_mb"] = torch.cuda.max_memory_allocated() / 2**20
    return result


def _rel(a: dict[str, float], b: dict[str, float]) -> dict[str, float]:
    return {k: abs(a[k] - b[k]) / max(abs(b[k]), 1e-8) for k in a if k in b}


def _max_rel(a: dict[str, float], b: dict[str, float]) -> float:
    """Largest relative difference over the losses (gradient norms excluded: they amplify round-off)."""
    return max(v for k, v in _rel(a, b).items() if "grad" not in k)


def _count(agent: Any) -> int:
    import torch

    mods = [agent.wm, agent.explorer, agent.achiever, agent.distance]
    mods += [t for t in agent.terms.values() if isinstance(t, torch.nn.Module)]
    return sum(p.numel() for m in mods for p in m.parameters())


def run(args: argparse.Namespace) -> int:
    result = measure(args)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        for k, v in result.items():
            print(f"{k:36s} {v:.4g}" if isinstance(v, float) else f"{k:36s} {v}")
    return 0
