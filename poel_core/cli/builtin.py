"""The kernel's own commands: ``plugins`` and ``purpose`` (they need no trainer; the task comes by name).

Every other command is a plugin's (the trainer's ``run``, ``experiment``,
``demo`` ..., the tabletop task's ``goals ...`` and ``bench sim``).
"""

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
from ..task import DEFAULT_TASK, get_task
from . import output

GROUP_HELP = {
    "goals": "the 24 evaluation goals: list, render, verify",
    "bench": "benchmarks that print numbers (JSON with --json)",
    "detector": "detector datasets, training and evaluation",
}


def commands() -> list[Command]:
    return [
        Command("plugins", "list installed plugins, their backends and status", _plugins_args, _plugins, "core"),
        Command("purpose", "ask an interpreter which scene objects serve a purpose", _purpose_args, _purpose, "core"),
    ]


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
    p.add_argument("--task", default=DEFAULT_TASK,
                   help=f"the task whose scene holds the objects (default: {DEFAULT_TASK})")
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


def scene_objects(spec: str | None, sim: str | None, sim_options: dict[str, Any] | None = None,
                  task: str = DEFAULT_TASK) -> list[SceneObject]:
    """The interpreter's input: given names, a JSON file, a simulator's scene, or the task's scene."""
    if spec and sim:
        raise ConfigError("--objects and --sim both given", "pass only one of them")
    if sim:
        simulator = get_registry().create("simulator", sim, scene=get_task(task).scene, **(sim_options or {}))
        try:
            return list(simulator.scene.objects)
        finally:
            simulator.close()
    if not spec:
        return list(get_task(task).scene.objects)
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
    known = {o.name: o for o in get_task(task).scene.objects}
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
    objects = scene_objects(args.objects, args.sim, options.get("sim"), args.task)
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


__all__ = ["commands", "parse_options", "scene_objects", "PoelError"]
