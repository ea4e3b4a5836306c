"""``poel bench sim``: how fast a simulator backend runs the environment.

Three numbers, measured separately on the same backend: a full environment
step (physics substeps plus one camera render, what a pixel-based agent
pays), the physics alone (control + substeps), and one render. Their ratio
shows the environment's own overhead: a full step should cost at most
1.3x the sum of its parts. Each is timed by the wall clock and by this
process's CPU time: on a shared machine the CPU figures (``*_cpu_ms``,
``env_steps_per_cpu_s``: steps per second of one busy core) are the ones
that stay comparable.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np

from poel_core.cli import output
from poel_core.registry import Command


def commands() -> list[Command]:
    return [Command("bench sim", "environment, physics and render speed of a simulator", _args, _run, "tabletop")]


def _args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sim", default="pybullet", help="simulator backend (default: pybullet)")
    p.add_argument("--steps", type=int, default=600, help="environment steps to time (default: 600)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random actions (default: 0)")
    p.add_argument("--json", action="store_true", help="print JSON")


def machine() -> dict[str, object]:
    """Where the numbers came from."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), cpu)
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(), "system": platform.system()}


def bench(sim_name: str, steps: int = 600, seed: int = 0) -> dict[str, object]:
    """Time ``steps`` env steps with random actions, the same count of physics-only steps, and renders."""
    from poel_task_tabletop.env import TabletopEnv

    env = TabletopEnv(sim_name, obs_mode="pixels")
    try:
        rng = np.random.default_rng(seed)
        actions = rng.uniform(-1.0, 1.0, size=(steps, env.action_space.shape[0])).astype(np.float32)
        env.reset(seed=seed)
        for a in actions[: min(20, steps)]:  # warm-up: caches, first render
            env.step(a)
        env.reset(seed=seed)
        clock = _Clock()
        for i, a in enumerate(actions):
            if (i + 1) % env.episode_length == 0:
                env.reset(seed=seed)
            env.step(a)
        env_s, env_cpu = clock.per(steps)

        sim, scene = env.sim, env.scene
        sim.reset(seed=seed)
        free = list(scene.robot.free_joints)
        target = np.array(scene.robot.home, dtype=float)
        clock = _Clock()
        for i, a in enumerate(actions):
            if (i + 1) % env.episode_length == 0:
                sim.reset(seed=seed)
                target = np.array(scene.robot.home, dtype=float)
            target[free] = np.clip(target[free] + a[:-1] * scene.robot.max_delta, -2.0, 2.0)
            sim.control(target, float((a[-1] + 1) / 2))
            sim.step(scene.substeps)
        physics_s, physics_cpu = clock.per(steps)

        clock = _Clock()
        for _ in range(steps):
            sim.render()
        render_s, render_cpu = clock.per(steps)
    finally:
        env.close()
    return {
        "sim": sim_name,
        "steps": steps,
        "substeps_per_step": env.scene.substeps,
        "image": [env.scene.camera.height, env.scene.camera.width],
        "env_steps_per_s": round(1.0 / env_s, 1),
        "env_step_ms": round(env_s * 1e3, 3),
        "physics_steps_per_s": round(1.0 / physics_s, 1),
        "physics_step_ms": round(physics_s * 1e3, 3),
        "physics_substeps_per_s": round(env.scene.substeps / physics_s, 1),
        "render_ms": round(render_s * 1e3, 3),
        "overhead_ratio": round(env_s / (physics_s + render_s), 3),
        "env_steps_per_cpu_s": round(1.0 / env_cpu, 1),
        "env_step_cpu_ms": round(env_cpu * 1e3, 3),
        "physics_step_cpu_ms": round(physics_cpu * 1e3, 3),
        "render_cpu_ms": round(render_cpu * 1e3, 3),
        "overhead_ratio_cpu": round(env_cpu / (physics_cpu + render_cpu), 3),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "machine": machine(),
    }


class _Clock:
    """Wall clock and process CPU time since construction."""

    def __init__(self) -> None:
        self.wall, self.cpu = time.perf_counter(), time.process_time()

    def per(self, n: int) -> tuple[float, float]:
        """(wall seconds, CPU seconds) per item over ``n`` items."""
        return (time.perf_counter() - self.wall) / n, (time.process_time() - self.cpu) / n


def _run(args: argparse.Namespace) -> int:
    from poel_core.errors import ConfigError

    if args.steps < 1:
        raise ConfigError("--steps must be at least 1", "e.g. --steps 600")
    result = bench(args.sim, args.steps, args.seed)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    rows = [
        ["env step (physics + 1 render)", f"{result['env_step_ms']:.2f} ms",
         f"{result['env_steps_per_s']:.0f} steps/s"],
        [f"physics only ({result['substeps_per_step']} substeps)", f"{result['physics_step_ms']:.2f} ms",
         f"{result['physics_steps_per_s']:.0f} steps/s"],
        [f"render {result['image'][1]}x{result['image'][0]}", f"{result['render_ms']:.2f} ms", "-"],
        ["env / (physics + render)", f"{result['overhead_ratio']:.2f}x", "-"],
    ]
    cpu = [f"{result['env_step_cpu_ms']:.2f} ms", f"{result['physics_step_cpu_ms']:.2f} ms",
           f"{result['render_cpu_ms']:.2f} ms", f"{result['overhead_ratio_cpu']:.2f}x"]
    rows = [[*r[:2], c, r[2]] for r, c in zip(rows, cpu, strict=True)]
    print(output.table(["measure", "wall", "cpu", "rate"], rows))
    print(f"{result['env_steps_per_cpu_s']:.0f} env steps per CPU second (one core)")
    m = result["machine"]
    print(f"on {m['cpu']} ({m['cores']} cores), python {m['python']}")
    return 0
