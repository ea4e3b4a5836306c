"""``poel goals render``, ``verify``, ``blind`` and ``wander``: goal images, the scripted proof, the shortcuts,
and what random actions find.

All work on any simulator backend: rendering needs only ``set_state`` and
``render``, verifying and the blind move only the Gymnasium environment, so
a new physics engine gets them for free.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from poel_core.cli import output
from poel_core.errors import ConfigError
from poel_core.registry import Command, get_registry
from poel_task_tabletop.goals import Goal, get_goal, goal_suite

#: ``goals verify`` on the full suite passes when at least this many goals succeed.
REQUIRED_SUCCESSES = 22
SHEET_COLUMNS = 6


def commands() -> list[Command]:
    return [
        Command("goals list", "list the 24 evaluation goals", _list_args, _list, "tabletop"),
        Command("goals render", "render the 24 goal images and a labelled contact sheet", _render_args, _render,
                "tabletop"),
        Command("goals verify", "prove the goals achievable with a scripted ground-truth controller", _verify_args,
                _verify, "tabletop"),
        Command("goals blind", "which goals the arm's posture alone achieves (a straight move, blind to the cubes)",
                _blind_args, _blind, "tabletop"),
        Command("goals wander", "what random actions from home or a near-cube start find, per simulator",
                _wander_args, _wander, "tabletop"),
    ]


def _list_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print JSON")


def _list(args: argparse.Namespace) -> int:
    goals = goal_suite()
    if args.json:
        print(json.dumps([{"goal": g.name, "category": g.category, "object": g.object, "box": g.box,
                           "target_xy": g.target_xy, "joints": list(g.joints), "description": g.description}
                          for g in goals], indent=2))
    else:
        print(output.table(["goal", "category", "object", "description"],
                           [[g.name, g.category, g.object or "-", g.description] for g in goals]))
    return 0


def _selected(names: list[str]) -> tuple[Goal, ...]:
    return tuple(get_goal(n) for n in names) if names else goal_suite()


# ---------------------------------------------------------------- render
def _render_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sim", default="pybullet", help="simulator backend (default: pybullet)")
    p.add_argument("-o", "--output", required=True, help="directory for the PNG files")
    p.add_argument("--size", type=int, default=None, help="image side in pixels (default: the scene camera's)")
    p.add_argument("--scale", type=int, default=3, help="upscaling of each tile in the contact sheet (default: 3)")
    p.add_argument("--goal", action="append", default=[], help="render only this goal (repeatable)")
    p.add_argument("--json", action="store_true", help="print the written files as JSON")


def render_goal_images(sim, goals: tuple[Goal, ...], size: int | None = None) -> dict[str, np.ndarray]:
    """Goal name -> RGB (H, W, 3) uint8 of the scene set to the goal's target state."""
    images = {}
    for goal in goals:
        sim.set_state(goal.target_state(sim.scene))
        images[goal.name] = sim.render(size, size).rgb
    sim.reset()
    return images


def contact_sheet(images: dict[str, np.ndarray], goals: tuple[Goal, ...], scale: int = 3,
                  columns: int = SHEET_COLUMNS):
    """A PIL image: every goal image upscaled ``scale`` times, in a grid, its name and category below it."""
    from PIL import Image, ImageDraw

    h, w = next(iter(images.values())).shape[:2]
    tw, th = w * scale, h * scale
    label_h, pad = 26, 6
    rows = -(-len(goals) // columns)
    sheet = Image.new("RGB", (columns * (tw + pad) + pad, rows * (th + label_h + pad) + pad), "white")
    draw = ImageDraw.Draw(sheet)
    for i, goal in enumerate(goals):
        x = pad + (i % columns) * (tw + pad)
        y = pad + (i // columns) * (th + label_h + pad)
        tile = Image.fromarray(images[goal.name]).resize((tw, th), Image.NEAREST)
        sheet.paste(tile, (x, y))
        draw.text((x, y + th + 2), goal.name, fill="black")
        draw.text((x, y + th + 13), goal.category, fill=(90, 90, 90))
    return sheet


def _render(args: argparse.Namespace) -> int:
    from PIL import Image

    out = Path(args.output)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create output directory {str(out)!r}: {exc}", "choose a writable path") from None
    goals = _selected(args.goal)
    registry = get_registry()
    if "set_state" not in registry.get("simulator", args.sim).capabilities:
        raise ConfigError(f"simulator {args.sim!r} cannot set a full state, so it cannot show goal states",
                          "use a backend with the set_state capability (see 'poel plugins')")
    sim = registry.create("simulator", args.sim)
    try:
        images = render_goal_images(sim, goals, args.size)
    finally:
        sim.close()
    written = []
    for goal in goals:
        path = out / f"{goal.name}.png"
        Image.fromarray(images[goal.name]).save(path)
        written.append(str(path))
    sheet_path = out / "contact_sheet.png"
    contact_sheet(images, goals, args.scale).save(sheet_path)
    if args.json:
        print(json.dumps({"sim": args.sim, "images": written, "contact_sheet": str(sheet_path)}, indent=2))
    else:
        print(f"wrote {len(written)} goal images and {sheet_path}")
    return 0


# ---------------------------------------------------------------- verify
def _verify_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sim", default="pybullet", help="simulator backend (default: pybullet)")
    p.add_argument("--goal", action="append", default=[], help="verify only this goal (repeatable)")
    p.add_argument("--seed", type=int, default=0, help="episode seed (default: 0)")
    p.add_argument("--require", type=int, default=None,
                   help=f"successes needed for exit code 0 (default: {REQUIRED_SUCCESSES} of the full suite, "
                        "or every selected goal)")
    p.add_argument("--json", action="store_true", help="print JSON: a list of {goal, category, object, success}")


def _verify(args: argparse.Namespace) -> int:
    from poel_task_tabletop.env import TabletopEnv
    from poel_task_tabletop.scripted import attempt

    goals = _selected(args.goal)
    env = TabletopEnv(args.sim, obs_mode="state")
    try:
        results = [attempt(env, g, seed=args.seed) for g in goals]
    finally:
        env.close()
    n_ok = sum(r.success for r in results)
    required = args.require
    if required is None:
        required = REQUIRED_SUCCESSES if len(goals) == len(goal_suite()) else len(goals)
    if args.json:
        print(json.dumps([{"goal": r.goal, "category": r.category, "object": r.object, "success": r.success}
                          for r in results], indent=2))
    else:
        rows = [[r.goal, r.category, r.object or "-", "yes" if r.success else "NO", r.plan_steps] for r in results]
        print(output.table(["goal", "category", "object", "success", "steps"], rows))
        print(f"{n_ok}/{len(results)} goals achieved on {args.sim} (need {required}; "
              f"episode length {env.episode_length} steps)")
    return 0 if n_ok >= required else 1


# ---------------------------------------------------------------- blind
def _blind_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sim", default="pybullet", help="simulator backend (default: pybullet)")
    p.add_argument("--goal", action="append", default=[], help="only this goal (repeatable; default: every goal "
                   "with a cube: reaching, pushing, pick-and-place)")
    p.add_argument("--seed", type=int, default=0, help="episode seed (default: 0)")
    p.add_argument("--json", action="store_true", help="print JSON: the move, the simulator and one record per goal")


def _blind(args: argparse.Namespace) -> int:
    """A measurement, not a check: exit 0 whatever the move achieves."""
    from dataclasses import asdict

    from poel_task_tabletop.blind import blind_attempt
    from poel_task_tabletop.env import TabletopEnv

    goals = _selected(args.goal) if args.goal else tuple(g for g in goal_suite() if g.object)
    env = TabletopEnv(args.sim, obs_mode="state")
    try:
        results = [blind_attempt(env, g, seed=args.seed) for g in goals]
    finally:
        env.close()
    solved = [r.goal for r in results if r.success and r.category not in ("posture", "reaching")]
    if args.json:
        print(json.dumps({"sim": args.sim, "seed": args.seed, "move": "every free joint straight from home to the "
                          "goal's posture at full speed, then held; the cubes never looked at",
                          "episode_length": env.episode_length, "goals": [asdict(r) for r in results],
                          "solved_blind": solved}, indent=2))
        return 0

    def cell(x: float | None) -> str:
        return "-" if x is None else f"{x:.3f}"

    rows = [[r.goal, r.category, "yes" if r.success else "no", cell(r.cube_moved_m), cell(r.closest_hand_m),
             cell(r.final_to_target_m)] for r in results]
    print(output.table(["goal", "category", "success", "cube moved (m)", "hand's closest (m)",
                        "cube to target (m)"], rows))
    print(f"{len(solved)} goal(s) beyond reaching solved by the arm's posture alone on {args.sim}"
          + (f": {', '.join(solved)}" if solved else ""))
    return 0


# ---------------------------------------------------------------- wander
def _wander_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sim", action="append", default=[],
                   help="simulator backend (repeatable, one column each; default: pybullet)")
    p.add_argument("--start", choices=("home", "near"), default="home",
                   help="episodes from the arm's home pose or near a cube, as POEL's and ALAN*'s starts")
    p.add_argument("--object", default=None, help="the cube of a near start (default: a random cube per episode)")
    p.add_argument("--episodes", type=int, default=30, help="episodes per simulator (default: 30)")
    p.add_argument("--length", type=int, default=None,
                   help="steps per episode (default: the scene's 150; the cpu preset trains on 50)")
    p.add_argument("--seed", type=int, default=0, help="seed of the starts and the actions (default: 0)")
    p.add_argument("--json", action="store_true", help="print JSON: one record per simulator")


def _wander(args: argparse.Namespace) -> int:
    """A measurement, not a check: exit 0 whatever the arm finds."""
    from dataclasses import asdict

    from poel_task_tabletop.env import TabletopEnv
    from poel_task_tabletop.wander import MOVED_M, PROXIMITY_NOTE, wander

    from .scene import DEFAULT_SCENE

    cubes = [c.name for c in DEFAULT_SCENE.cubes]
    if args.object is not None and args.object not in cubes:
        raise ConfigError(f"unknown cube {args.object!r}", f"choose one of: {', '.join(cubes)}")
    if args.object is not None and args.start != "near":
        raise ConfigError("--object names the cube of a near start", "add --start near, or leave --object out")
    for name, value in (("--episodes", args.episodes), ("--length", args.length)):
        if value is not None and value < 1:
            raise ConfigError(f"{name} must be at least 1, got {value}", f"e.g. {name} 30")
    results = []
    for sim in args.sim or ["pybullet"]:
        env = TabletopEnv(sim, obs_mode="state", episode_length=args.length)
        try:
            results.append(wander(env, args.episodes, args.start, args.object, args.seed))
        finally:
            env.close()
    if args.json:
        print(json.dumps({"seed": args.seed, "actions": "uniform in [-1, 1] per dimension",
                          "results": [asdict(r) for r in results]}, indent=2))
        return 0
    rows = [["hand's step (m)", *(f"{r.hand_step_m:.3f}" for r in results)]]
    for cube in cubes:
        rows += [[f"{cube}: near", *(f"{r.near[cube]:.3f}" for r in results)],
                 [f"{cube}: lifted", *(f"{r.lifted[cube]:.4f}" for r in results)],
                 [f"{cube}: largest move (m)", *(f"{r.cube_moved_m[cube]:.3f}" for r in results)],
                 [f"{cube}: episodes moved", *(f"{r.moved_episodes[cube]:.2f}" for r in results)]]
    print(output.table(["per step, or per episode", *(r.sim for r in results)], rows))
    first = results[0]
    print(f"{first.episodes} episodes of {first.steps // first.episodes} random actions from {first.start} per "
          f"simulator, seed {args.seed}; near: {PROXIMITY_NOTE}; moved: over {MOVED_M:.2f} m in the table plane")
    return 0
