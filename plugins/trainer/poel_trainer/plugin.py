"""Entry point of the trainer plugin: its commands (run, eval, purpose, experiment, demo, report, ...)."""

from __future__ import annotations

from poel_core import hookimpl


@hookimpl
def poel_commands(register):
    from .cli import agent_file, demo, experiment, purpose, report, run

    for module in (demo, agent_file, report, run, purpose, experiment):
        for cmd in module.commands():
            register(cmd.name, cmd.help, cmd.configure, cmd.run)
