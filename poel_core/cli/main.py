"""Entry point of ``poel``: parse, dispatch, and turn user errors into one line + exit 2.

Commands may be one word (``plugins``) or two (``goals render``); two-word
commands share a group parser, so plugins can add ``bench NAME`` or
``goals verify`` next to the core's own.
"""

from __future__ import annotations

import argparse
import sys
import traceback
from collections.abc import Sequence

from ..errors import PoelError
from ..registry import Command, get_registry
from . import builtin


class _Parser(argparse.ArgumentParser):
    """argparse that raises instead of exiting, so errors print our one-line format."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise PoelError(message, f"see '{self.prog} --help'")


def build_parser(commands: Sequence[Command]) -> argparse.ArgumentParser:
    parser = _Parser(prog="poel", description="Purpose-directed open-ended robot learning.")
    parser.add_argument("--debug", action="store_true", help="show full tracebacks")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    groups: dict[str, argparse._SubParsersAction] = {}
    for cmd in sorted(commands, key=lambda c: c.name):
        words = cmd.name.split()
        if len(words) == 1:
            p = sub.add_parser(words[0], help=cmd.help, description=cmd.help)
        else:
            group, leaf = words[0], " ".join(words[1:])
            if group not in groups:
                gp = sub.add_parser(group, help=builtin.GROUP_HELP.get(group, f"{group} commands"))
                groups[group] = gp.add_subparsers(dest="subcommand", metavar="SUBCOMMAND", parser_class=_Parser)
                gp.set_defaults(_group_parser=gp)
            p = groups[group].add_parser(leaf, help=cmd.help, description=cmd.help)
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show full tracebacks")
        cmd.configure(p)
        p.set_defaults(_run=cmd.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    try:
        registry = get_registry()
        commands = builtin.commands() + list(registry.commands.values())
        parser = build_parser(commands)
        args = parser.parse_args(argv)
        run = getattr(args, "_run", None)
        if run is None:
            (getattr(args, "_group_parser", None) or parser).print_help()
            return 2 if args.command is None or hasattr(args, "_group_parser") else 0
        return int(run(args) or 0)
    except PoelError as exc:
        if debug:
            traceback.print_exc()
        print(f"error: {exc.message}" + (f" ({exc.hint})" if exc.hint else ""), file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0

