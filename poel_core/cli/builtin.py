"""The core's own commands: ``plugins``, ``purpose``, ``goals list``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from ..errors import ConfigError, PoelError
from ..options import setting_key
from ..records import SceneObject
from ..registry import Command, get_registry
from . import agent_file, bench_sim, goals, output, report

GROUP_HELP = {
    "goals": "the 24 evaluation goals: list, render, verify",
    "bench": "benchmarks that print numbers (JSON with --json)",
    "detector": "detector datasets, training and evaluation",
}


def commands() -> list[Command]:
    return [
        Command("plugins", "list installed plugins, their backends and status", _plugins_args, _plugins, "core"),
        Command("purpose", "ask an interpreter which scene objects serve a purpose", _purpose_args, _purpose, "core"),
        Command("goals list", "list the 24 evaluation goals", _goals_args, _goals_list, "core"),
        Command("demo", "the main job with offline defaults (what 'make demo' runs)", _demo_args, _demo, "core"),
        *goals.commands(),
        *bench_sim.commands(),
        *agent_file.commands(),
        *report.commands(),
    ] + _run_commands() + _experiment_commands()


def _experiment_commands() -> list[Command]:
    from .experiment import commands as experiment_commands

    return experiment_commands()


def _run_commands() -> list[Command]:
    from .run import commands as run_commands

    return run_commands()


# ---------------------------------------------------------------- demo
def _demo_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--purpose", default="learn to manipulate blue objects", help="the purpose sentence")
    p.add_argument("--sim", default="pybullet", help="simulator backend (default: pybullet)")
    p.add_argument("--detector", default="oracle", help="detector backend (default: oracle)")
    p.add_argument("--interpreter", default="rule", help="interpreter backend (default: rule)")
    p.add_argument("--config", default="cpu", help="agent preset (default: cpu)")
    p.add_argument("--steps", type=int, default=2000, help="env steps of the training run (default: 2000)")
    p.add_argument("--logdir", default="runs/demo", help="run directory (default: runs/demo; resumed if present)")
    p.add_argument("--trained-dir", default="runs/demo-trained",
                   help="where the shipped trained agent's evaluation and videos go (default: runs/demo-trained)")
    p.add_argument("--no-trained", action="store_true", help="skip the shipped trained agent; only the short run")


def _demo(args: argparse.Namespace) -> int:
    """POEL end to end: purpose -> detector -> interpreter -> short training run -> evaluation table and plot."""
    from pathlib import Path

    from ..experiment.plots import figure2, focus_plot
    from ..experiment.results import collect, results_table, table_markdown, write_tables
    from ..launch import LaunchSpec, launch

    if not args.no_trained:
        _demo_trained(args.config, Path(args.trained_dir))
    print(f"POEL demo{'' if args.no_trained else ', part 2 (the pipeline)'}: purpose {args.purpose!r}, {args.sim} + "
          f"{args.detector} detector + {args.interpreter} interpreter, {args.steps} env steps of the "
          f"{args.config!r} preset -> {args.logdir}")
    spec = LaunchSpec(sim=args.sim, agent="lexa", preset=args.config, method="poel", purpose=args.purpose,
                      detector=args.detector, interpreter=args.interpreter, steps=args.steps, logdir=args.logdir,
                      resume=(Path(args.logdir) / "run.json").exists(),
                      overrides=[f"run.eval_every={max(args.steps // 2, 1)}", "run.eval_episodes=1",
                                 "run.checkpoint_every=500"])
    launch(spec)
    groups = collect([args.logdir])
    rows = results_table(groups)
    files = write_tables(rows, Path(args.logdir) / "results")
    figs = [figure2(groups, Path(args.logdir) / "figure2.png"), focus_plot(groups, Path(args.logdir) / "focus.png")]
    print()
    print(table_markdown(rows))
    print("\nwrote: " + ", ".join(str(f) for f in files + figs))
    if not args.no_trained:
        print(f"({args.steps} env steps show the pipeline, not learning: the trained agent's table is part 1, "
              f"in {args.trained_dir})")
    print("the reproduction of the paper at 100,000 steps, POEL against LEXA, with the measured reasons: "
          "docs/results.md")
    return 0


def _demo_trained(preset: str, out: Path) -> None:
    """The trained agent the lexa plugin ships for ``preset``, on the 24 goals: table, JSON and per-goal videos.

    This is the table a newcomer should see first: the short demo run only shows the pipeline (2000 steps
    train nothing yet), while the shipped agent had 100,000 steps (see docs/results.md).
    """
    from ..report import video
    from ..run import evaluate_run
    from ..run.agentfile import read, trained_agent

    path = trained_agent("lexa", preset)
    if path is None:
        print(f"(the lexa plugin ships no trained agent for the {preset!r} preset; skipping that part)")
        return
    shipped = read(path)
    print(f"POEL demo, part 1: the shipped trained LEXA agent ({shipped.step:,} env steps of the {preset!r} preset "
          f"on {shipped.sim}; {path.name}) on the 24 goals, 1 episode each -> {out}")
    recorder = video.MediaRecorder(size=128) if video.encoder_available() else None
    result = evaluate_run(path, episodes=1, recorder=recorder)
    out.mkdir(parents=True, exist_ok=True)
    (out / "eval.json").write_text(json.dumps(result, indent=2))
    rows = [[goal, f"{value:.2f}"] for goal, value in result["goals"].items()]
    print(output.table(["goal", "success"], rows))
    print()
    print(output.table(["category", "success"], [[k, f"{v:.2f}"] for k, v in result["categories"].items()]))
    if shipped.evaluation is not None:
        print(f"(its evaluation in training, {shipped.evaluation['episodes']} episodes per goal: all "
              f"{shipped.evaluation['categories']['all']:.2f}; 'poel eval {path} --episodes 3' repeats it)")
    if recorder is not None:
        manifest = video.save(out / "videos", recorder.episodes, "mp4",
                              {k: result[k] for k in ("run", "checkpoint", "step", "sim", "agent", "start")})
        print(f"wrote {out / 'eval.json'} and {len(recorder.episodes)} videos, one per goal, in {manifest.parent}")
    else:
        print(f"wrote {out / 'eval.json'} (no videos: install imageio and imageio-ffmpeg for them)")
    print()


# ---------------------------------------------------------------- plugins
def _plugins_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print JSON")


def _plugins(args: argparse.Namespace) -> int:
    rows = get_registry().describe()
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    table = []
    for r in rows:
        names = ", ".join(f"{b['kind']}:{b['name']}" for b in r["backends"]) or "-"
        if r["commands"]:
            names += " | commands: " + ", ".join(r["commands"])
        status = "ok" if r["status"] == "ok" else f"failed: {r['error']}"
        table.append([r["plugin"], r["distribution"], r["version"] or "-", status, names])
    print(output.table(["plugin", "distribution", "version", "status", "offers"], table))
    options = [[f"{b['kind']}:{b['name']}", setting_key(b["kind"], b["name"], o["name"]), o["type"],
                json.dumps(o["default"]), o["help"] + (f" (env {o['env']})" if o["env"] else "")]
               for r in rows for b in r["backends"] for o in b["options"]]
    if options:
        print("\noptions (--set KEY=VALUE on run, experiment, purpose, listen, eval):")
        print(output.table(["backend", "key", "type", "default", "help"], options))
    return 0


# ---------------------------------------------------------------- purpose
def _purpose_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("text", nargs="?", help="the purpose, e.g. 'learn to manipulate blue objects'")
    p.add_argument("--interpreter", default="rule", help="interpreter backend name (default: rule)")
    p.add_argument("--objects", help="comma-separated object names, or a JSON file of scene objects")
    p.add_argument("--sim", help="take the objects from this simulator's ground truth")
    p.add_argument("--audio", help="a WAV file with the spoken purpose (needs a speech plugin)")
    p.add_argument("--speech", default="whisper", help="speech backend for --audio (default: whisper)")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="a backend option: interpreter.KEY (e.g. interpreter.model=PATH for llava), speech.KEY, "
                   "sim.KEY (with --sim); 'poel plugins' lists each backend's options (repeatable)")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="the same as --set interpreter.KEY=VALUE (repeatable)")
    p.add_argument("--json", action="store_true", help="print JSON")


def purpose_options(args: argparse.Namespace) -> dict[str, dict[str, Any]]:
    """The checked backend options of ``poel purpose``: ``--set`` items plus ``--option`` for the interpreter."""
    from ..options import interpreter_shorthand, resolve_all, split

    sets, rest = split(list(args.set) + interpreter_shorthand(args.option))
    if rest:
        raise ConfigError(f"--set {rest[0]!r} is not a backend option",
                          "poel purpose takes interpreter.KEY=VALUE, speech.KEY=VALUE and sim.KEY=VALUE")
    backends = {"interpreter": args.interpreter, "speech": args.speech} | ({"sim": args.sim} if args.sim else {})
    return resolve_all(sets, backends)


def parse_options(items: list[str]) -> dict[str, Any]:
    """KEY=VALUE strings -> dict, values parsed as JSON when they parse."""
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"option {item!r} is not KEY=VALUE", "write it as --option key=value")
        k, v = item.split("=", 1)
        try:
            out[k.strip()] = json.loads(v)
        except json.JSONDecodeError:
            out[k.strip()] = v
    return out


def scene_objects(spec: str | None, sim: str | None, sim_options: dict[str, Any] | None = None) -> list[SceneObject]:
    """The interpreter's input: given names, a JSON file, a simulator's scene, or the default scene."""
    from ..scene import DEFAULT_SCENE

    if spec and sim:
        raise ConfigError("--objects and --sim both given", "pass only one of them")
    if sim:
        simulator = get_registry().create("simulator", sim, **(sim_options or {}))
        try:
            return list(simulator.scene.objects)
        finally:
            simulator.close()
    if not spec:
        return list(DEFAULT_SCENE.objects)
    path = Path(spec)
    if path.suffix == ".json":
        if not path.exists():
            raise ConfigError(f"objects file {spec!r} does not exist", "check the path")
        try:
            data = json.loads(path.read_text())
            return [SceneObject(o["name"], o.get("colour", ""), o.get("kind", ""), tuple(o.get("size", (0, 0, 0))))
                    for o in data]
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ConfigError(f"objects file {spec!r} is not a JSON list of objects: {exc}",
                              'write [{"name": "blue_cube", "colour": "blue", "kind": "cube"}, ...]') from None
    known = {o.name: o for o in DEFAULT_SCENE.objects}
    objects = []
    for name in [n.strip() for n in spec.split(",") if n.strip()]:
        if name in known:
            objects.append(known[name])
        else:  # "yellow_ball" -> colour yellow, kind ball
            colour, _, kind = name.partition("_")
            objects.append(SceneObject(name, colour if kind else "", kind or colour, (0.0, 0.0, 0.0)))
    if not objects:
        raise ConfigError("--objects is empty", "give names like red_cube,blue_cube")
    return objects


def _purpose(args: argparse.Namespace) -> int:
    registry = get_registry()
    if args.audio and args.text:
        raise ConfigError("both a purpose text and --audio given", "pass only one of them")
    options = purpose_options(args)  # every option checked before any backend is built
    objects = scene_objects(args.objects, args.sim, options.get("sim"))
    source = "text"
    if args.audio:
        from ..speech import scene_vocabulary

        stt = registry.create("speech", args.speech, **options["speech"])
        heard = stt.transcribe(args.audio, vocabulary=scene_vocabulary(objects))
        text, source = heard.text, "speech"
    elif args.text:
        text = args.text
    else:
        raise ConfigError("no purpose given", "pass it as text, e.g. poel purpose \"learn to lift blue cubes\"")
    interpreter = registry.create("interpreter", args.interpreter, **options["interpreter"])
    result = registry.check_interpretation(args.interpreter, interpreter.interpret(text, objects))
    payload = result.to_dict() | {"source": source}
    if args.json:
        print(json.dumps(payload, indent=2))
    else:
        status = "matched" if result.matched else "NO MATCH"
        print(f"purpose:     {text}" + (" (heard)" if source == "speech" else ""))
        print(f"interpreter: {result.interpreter}" + (f" ({result.model})" if result.model else ""))
        print(f"relevant:    {', '.join(result.relevant) or '-'}  [{status}]")
        print(f"rationale:   {result.rationale}")
    if not result.matched:  # the interpretation is printed above; the exit code is that of any bad input
        print("error: the purpose selects no object of the scene (rephrase it to name one of them)", file=sys.stderr)
        return 2
    return 0


# ---------------------------------------------------------------- goals
def _goals_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print JSON")


def _goals_list(args: argparse.Namespace) -> int:
    from ..goals import goal_suite

    goals = goal_suite()
    if args.json:
        print(json.dumps([{"goal": g.name, "category": g.category, "object": g.object, "box": g.box,
                           "target_xy": g.target_xy, "joints": list(g.joints), "description": g.description}
                          for g in goals], indent=2))
    else:
        print(output.table(["goal", "category", "object", "description"],
                           [[g.name, g.category, g.object or "-", g.description] for g in goals]))
    return 0


__all__ = ["commands", "parse_options", "scene_objects", "PoelError"]
