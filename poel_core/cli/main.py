"""Entry point of ``poel``: parse, dispatch, and turn user errors into one line + exit 2.

A plugin command whose set-up raises is dropped with its plugin. Exit codes: 0 done; 2 a problem the user
can fix; 130 interrupted; 141 stdout was closed before the output was written (files are written all the same).
"""

from __future__ import annotations

import argparse
import errno
import os
import sys
import traceback
from collections.abc import Sequence

from ..errors import PoelError
from ..registry import Command, Registry, get_registry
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
    leaves = {g: sorted(c.name.split(maxsplit=1)[1] for c in commands if c.name.startswith(g + " "))
              for g in {c.name.split()[0] for c in commands}}  # group -> its subcommands, for the group's help
    for cmd in sorted(commands, key=lambda c: c.name):
        words = cmd.name.split()
        if len(words) == 1:
            p = sub.add_parser(words[0], help=cmd.help, description=cmd.help)
        else:
            group, leaf = words[0], " ".join(words[1:])
            if group not in groups:
                gp = sub.add_parser(group, help=f"{group} commands: {', '.join(leaves[group])}")
                groups[group] = gp.add_subparsers(dest="subcommand", metavar="SUBCOMMAND", parser_class=_Parser)
                gp.set_defaults(_group_parser=gp)
            p = groups[group].add_parser(leaf, help=cmd.help, description=cmd.help)
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show full tracebacks")
        cmd.configure(p)
        p.set_defaults(_run=cmd.run)
    return parser


#: Exit code when stdout was closed under us (128 + SIGPIPE, what a shell reports for a killed writer).
EXIT_BROKEN_PIPE = 141

#: OS errors the user fixes (space, permissions, a read-only disk): one line and exit 2, not a traceback.
USER_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EACCES, errno.EPERM, errno.EROFS}


def usable_commands(registry: Registry) -> list[Command]:
    """The core's commands plus every plugin command whose ``configure`` works on a scratch parser (else refused)."""
    core = builtin.commands()
    registry.reserve_commands(c.name for c in core)
    for cmd in list(registry.commands.values()):
        if cmd.name not in registry.commands:  # its plugin was refused a moment ago
            continue
        try:
            scratch = _Parser(prog=f"poel {cmd.name}")
            scratch.add_argument("--debug", action="store_true")
            cmd.configure(scratch)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:
            registry.refuse(cmd.plugin, exc)
    return core + list(registry.commands.values())


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's final flush into a closed pipe stays quiet."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    try:
        registry = get_registry()
        commands = usable_commands(registry)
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
    except OSError as exc:
        if isinstance(exc, BrokenPipeError):
            _silence_stdout()
            print("error: stdout was closed before all output was written (everything else finished)",
                  file=sys.stderr)
            return EXIT_BROKEN_PIPE
        if exc.errno not in USER_ERRNOS:
            raise
        if debug:
            traceback.print_exc()
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"error: {exc.strerror or exc}{where}; files written before it are intact "
              "(free space or fix the permissions, then rerun; a run continues with --resume)", file=sys.stderr)
        return 2

