"""Entry point of the ``tabletop`` task plugin: the task record and its commands (``goals ...``, ``bench sim``)."""

from __future__ import annotations

from poel_core import TaskBackend, hookimpl


def _make():
    from .task import TabletopTask

    return TabletopTask()


@hookimpl
def poel_tasks():
    from .env import register

    register()  # poel/Tabletop-v0 is usable as soon as the plugins are loaded
    return [TaskBackend("tabletop", _make, "the paper's tabletop: Kuka iiwa, 3 cubes, 2 open boxes, 24 goals")]


@hookimpl
def poel_commands(register):
    from . import bench_sim, commands

    for cmd in (*commands.commands(), *bench_sim.commands()):
        register(cmd.name, cmd.help, cmd.configure, cmd.run)
