"""``poel purpose``: ask an interpreter which scene objects serve a purpose (the first stage of ``poel run``).

It builds no agent and no environment: the objects come from ``--objects``,
a simulator's ground truth (``--sim``) or the task's scene (``--task``).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from poel_core.cli.builtin import scene_objects
from poel_core.errors import ConfigError
from poel_core.registry import Command, get_registry
from poel_core.task import DEFAULT_TASK


def commands() -> list[Command]:
    return [Command("purpose", "ask an interpreter which scene objects serve a purpose", _purpose_args, _purpose,
                    "trainer")]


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
    from poel_core.options import interpreter_shorthand, resolve_all, split

    sets, rest = split(list(args.set) + interpreter_shorthand(args.option))
    if rest:
        raise ConfigError(f"--set {rest[0]!r} is not a backend option",
                          "poel purpose takes interpreter.KEY=VALUE, speech.KEY=VALUE and sim.KEY=VALUE")
    backends = {"interpreter": args.interpreter, "speech": args.speech} | ({"sim": args.sim} if args.sim else {})
    return resolve_all(sets, backends)


def _purpose(args: argparse.Namespace) -> int:
    registry = get_registry()
    if args.audio and args.text:
        raise ConfigError("both a purpose text and --audio given", "pass only one of them")
    options = purpose_options(args)  # every option checked before any backend is built
    objects = scene_objects(args.objects, args.sim, options.get("sim"), args.task)
    text, source = args.text, "text"
    if args.audio:
        from poel_core.speech import scene_vocabulary

        stt = registry.create("speech", args.speech, **options["speech"])
        text, source = stt.transcribe(args.audio, vocabulary=scene_vocabulary(objects)).text, "speech"
    elif not args.text:
        raise ConfigError("no purpose given", "pass it as text, e.g. poel purpose \"learn to lift blue cubes\"")
    interpreter = registry.create("interpreter", args.interpreter, **options["interpreter"])
    result = registry.check_interpretation(args.interpreter, interpreter.interpret(text, objects))
    if args.json:
        print(json.dumps(result.to_dict() | {"source": source}, indent=2))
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
