"""The kernel's one command, ``plugins`` (every other is a plugin's), and the helpers plugin commands share."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from ..config import parse_value
from ..errors import ConfigError, PoelError
from ..options import key_values, setting_key
from ..records import SceneObject
from ..registry import Command, get_registry
from ..task import DEFAULT_TASK, get_task
from . import output


def commands() -> list[Command]:
    return [
        Command("plugins", "list installed plugins, their backends and status", _plugins_args, _plugins, "core"),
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
        offers = ", ".join(f"{b['kind']}:{b['name']}" for b in r["backends"]) or "-"
        offers += (" | commands: " + ", ".join(r["commands"])) if r["commands"] else ""
        status = "ok" if r["status"] == "ok" else f"failed: {r['error']}"
        table.append([r["plugin"], r["distribution"], r["version"] or "-", status, offers])
    print(output.table(["plugin", "distribution", "version", "status", "offers"], table))
    options = [[f"{b['kind']}:{b['name']}", setting_key(b["kind"], b["name"], o["name"]), o["type"],
                json.dumps(o["default"]), o["help"] + (f" (env {o['env']})" if o["env"] else "")]
               for r in rows for b in r["backends"] for o in b["options"]]
    if options:
        print("\noptions (--set KEY=VALUE on run, experiment, purpose, listen, eval):")
        print(output.table(["backend", "key", "type", "default", "help"], options))
    return 0


def parse_options(items: list[str]) -> dict[str, Any]:
    """KEY=VALUE strings -> dict, values parsed as JSON when they parse."""
    return {key: parse_value(raw) for key, raw in key_values(items)}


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
            return [SceneObject(o["name"], o.get("colour", ""), o.get("kind", ""), tuple(o.get("size", (0, 0, 0))))
                    for o in json.loads(path.read_text())]
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ConfigError(f"objects file {spec!r} is not a JSON list of objects: {exc}",
                              'write [{"name": "blue_cube", "colour": "blue", "kind": "cube"}, ...]') from None
    scene = get_task(task).scene.objects
    objects = [SceneObject.named(n.strip(), scene) for n in spec.split(",") if n.strip()]
    if not objects:
        raise ConfigError("--objects is empty", "give names like red_cube,blue_cube")
    return objects


__all__ = ["commands", "parse_options", "scene_objects", "PoelError"]
