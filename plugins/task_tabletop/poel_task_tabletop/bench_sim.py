"""``poel bench sim``: how fast a simulator backend runs the environment.

Three numbers, measured separately on the same backend: a full environment
step (physics substeps plus one camera render, what a pixel-based agent
pays), the physics alone (control + substeps), and one render. Their ratio
shows the environment's own overhead: a full step should cost at most
1.3x the sum of its parts. Each is timed by the wall clock and by this
process's CPU time: on a shared machine the CPU figures (``*_cpu_ms``,
``env_steps_per_cpu_s``: steps per second of one busy core) are the ones
that stay comparable.

``--policy scripted`` times the 24 goals' scripted plans instead of random
actions: they push, grasp, lift and place the cubes, so the physics is
timed in contact with them (random actions from home seldom touch a cube),
inside the env's own steps. It also counts the plans that succeed, so a
cheaper solver setting (``--set sim.solver_iterations=N``) shows its cost
in fidelity beside its speed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from poel_core import options
from poel_core.cli import output
from poel_core.registry import Command

POLICIES = ("random", "scripted")

if TYPE_CHECKING:
    from poel_task_tabletop.env import TabletopEnv


def commands() -> list[Command]:
    return [Command("bench sim", "environment, physics and render speed of a simulator", _args, _run, "tabletop")]


def _args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sim", default="pybullet", help="simulator backend (default: pybullet)")
    p.add_argument("--steps", type=int, default=600, help="environment steps to time (default: 600)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random actions (default: 0)")
    p.add_argument("--policy", choices=POLICIES, default="random",
                   help="random actions, or the 24 goals' scripted plans (in contact with the cubes; ignores --steps)")
    p.add_argument("--set", action="append", default=[], metavar="sim.KEY=VALUE",
                   help="a simulator option, as on 'poel run' (repeatable; 'poel plugins' lists them)")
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


def bench(sim_name: str, steps: int = 600, seed: int = 0, policy: str = "random",
          sim_options: dict[str, object] | None = None) -> dict[str, object]:
    """Time env steps, physics and renders of ``sim_name`` under ``policy`` (see the module docstring)."""
    from poel_task_tabletop.env import TabletopEnv

    env = TabletopEnv(sim_name, obs_mode="pixels", sim_options=sim_options)
    if policy == "scripted":
        return _bench_scripted(env, seed, sim_options or {})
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
    return _report(env, "random", sim_options, steps, (env_s, env_cpu), (physics_s, physics_cpu),
                   (render_s, render_cpu)) | {
        "physics_steps_per_s": round(1.0 / physics_s, 1),
        "physics_substeps_per_s": round(env.scene.substeps / physics_s, 1),
        "overhead_ratio": round(env_s / (physics_s + render_s), 3),
        "overhead_ratio_cpu": round(env_cpu / (physics_cpu + render_cpu), 3),
    }


def _report(env: TabletopEnv, policy: str, sim_options: dict[str, object] | None, steps: int,
            env_t: tuple[float, float], physics_t: tuple[float, float],
            render_t: tuple[float, float]) -> dict[str, object]:
    """The keys both policies report; each ``*_t`` is (wall, CPU) seconds per env step."""
    return {
        "sim": env.sim_name,
        "policy": policy,
        "sim_options": dict(sim_options or {}),
        "steps": steps,
        "episode_length": env.episode_length,
        "substeps_per_step": env.scene.substeps,
        "image": [env.scene.camera.height, env.scene.camera.width],
        "env_steps_per_s": round(1.0 / env_t[0], 1),
        "env_step_ms": round(env_t[0] * 1e3, 3),
        "physics_step_ms": round(physics_t[0] * 1e3, 3),
        "render_ms": round(render_t[0] * 1e3, 3),
        "env_steps_per_cpu_s": round(1.0 / env_t[1], 1),
        "env_step_cpu_ms": round(env_t[1] * 1e3, 3),
        "physics_step_cpu_ms": round(physics_t[1] * 1e3, 3),
        "render_cpu_ms": round(render_t[1] * 1e3, 3),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "machine": machine(),
    }


def _bench_scripted(env: TabletopEnv, seed: int, sim_options: dict[str, object]) -> dict[str, object]:
    """Every goal's scripted attempt from the standard start; physics and renders timed inside the env's steps."""
    from poel_task_tabletop.goals import goal_suite
    from poel_task_tabletop.scripted import attempt

    timed = _TimedSim(env.sim)
    env.sim = timed
    outcomes: dict[str, bool] = {}
    categories: dict[str, list[bool]] = {}
    try:
        attempt(env, goal_suite(env.scene)[0], seed=seed)  # warm-up: caches, first render
        timed.reset_clocks()
        clock = _Clock()
        for goal in goal_suite(env.scene):
            result = attempt(env, goal, seed=seed)
            outcomes[goal.name] = bool(result.success)
            categories.setdefault(goal.category, []).append(bool(result.success))
        steps = len(outcomes) * env.episode_length
        env_s, env_cpu = clock.per(steps)
    finally:
        env.close()
    physics = (timed.physics[0] / steps, timed.physics[1] / steps)
    render = (timed.render_time[0] / steps, timed.render_time[1] / steps)
    return _report(env, "scripted", sim_options, steps, (env_s, env_cpu), physics, render) | {
        "scripted_successes": sum(outcomes.values()),
        "scripted_goals": len(outcomes),
        "scripted_by_category": {c: f"{sum(v)}/{len(v)}" for c, v in categories.items()},
        "scripted_failed": sorted(k for k, v in outcomes.items() if not v),
    }


class _TimedSim:
    """A simulator whose ``step`` and ``render`` add their (wall, CPU) seconds up; the rest passes through."""

    def __init__(self, sim: Any) -> None:
        self._sim = sim
        self.reset_clocks()

    def reset_clocks(self) -> None:
        self.physics = [0.0, 0.0]
        self.render_time = [0.0, 0.0]

    def step(self, n: int = 1) -> None:
        w, c = time.perf_counter(), time.process_time()
        self._sim.step(n)
        self.physics[0] += time.perf_counter() - w
        self.physics[1] += time.process_time() - c

    def render(self, *args: Any, **kwargs: Any) -> Any:
        w, c = time.perf_counter(), time.process_time()
        frame = self._sim.render(*args, **kwargs)
        self.render_time[0] += time.perf_counter() - w
        self.render_time[1] += time.process_time() - c
        return frame

    def __getattr__(self, name: str) -> Any:
        return getattr(self._sim, name)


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
    sets, rest = options.split(args.set)
    if rest:
        raise ConfigError(f"--set {rest[0]!r} is not a simulator option",
                          "bench sim takes only sim.KEY=VALUE ('poel plugins' lists them)")
    sim_options = options.resolve_all(sets, {"sim": args.sim})["sim"]
    result = bench(args.sim, args.steps, args.seed, args.policy, sim_options)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    if args.policy == "scripted":
        return _print_scripted(result)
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
    _print_machine(result)
    return 0


def _print_machine(result: dict[str, object]) -> None:
    m = result["machine"]
    print(f"on {m['cpu']} ({m['cores']} cores), python {m['python']}")


def _print_scripted(result: dict[str, object]) -> int:
    rows = [
        ["env step (physics + 1 render + plan)", f"{result['env_step_ms']:.2f} ms",
         f"{result['env_step_cpu_ms']:.2f} ms"],
        [f"physics ({result['substeps_per_step']} substeps)", f"{result['physics_step_ms']:.2f} ms",
         f"{result['physics_step_cpu_ms']:.2f} ms"],
        [f"render {result['image'][1]}x{result['image'][0]}", f"{result['render_ms']:.2f} ms",
         f"{result['render_cpu_ms']:.2f} ms"],
    ]
    print(output.table(["measure (scripted plans, per env step)", "wall", "cpu"], rows))
    print(f"scripted plans that succeed: {result['scripted_successes']}/{result['scripted_goals']} "
          f"({', '.join(f'{k} {v}' for k, v in result['scripted_by_category'].items())})")
    _print_machine(result)
    return 0
