"""The hook specifications every POEL plugin implements a subset of.

A plugin is a module (or object) with functions marked ``@poel_core.hookimpl``
whose names match the specs below, exposed through an entry point in the
``poel`` group (``[project.entry-points.poel] my_sim = "my_package.plugin"``).
``docs/plugins.md`` has a runnable example of every hook.

Collection hooks return an iterable of typed backend records; one plugin may
offer several backends and several plugins backends of one kind. A record's
``options`` (:class:`~poel_core.records.Option`) declare what ``--set
<section>.<name>=V`` may pass to its factory.

Run hooks (:data:`RUN_HOOKS`) are called by the training loop. An installed
plugin implements them like any hook; a run's own callbacks (a method's
extra replay fields and metrics, the purpose record) are objects with
``@hookimpl`` methods of the same names, registered for that run only (a
callback with none is an error: the loop has no other extension mechanism).
An implementation takes only the arguments it needs.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Any

import pluggy

from .records import (
    AgentBackend,
    DetectorBackend,
    InterpreterBackend,
    RewardBackend,
    SimulatorBackend,
    SpeechBackend,
    TaskBackend,
)

PROJECT = "poel"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def poel_simulators() -> Iterable[SimulatorBackend]:
    """Simulators: ``factory(scene=SCENE, **options)`` -> a :class:`poel_core.simulator.Simulator`.

    Heavy imports go inside the factory. The protocol's docstring states the
    conventions (units, quaternion order, joint chain, segmentation ids).
    """


@hookspec
def poel_detectors() -> Iterable[DetectorBackend]:
    """Object detectors: ``detect(frame, simulator=None) -> list[Detection]`` (:mod:`poel_core.detector`)."""


@hookspec
def poel_interpreters() -> Iterable[InterpreterBackend]:
    """Purpose interpreters: ``interpret(purpose, objects, image=None) -> Interpretation``.

    See :class:`poel_core.interpreter.Interpreter`.
    """


@hookspec
def poel_rewards() -> Iterable[RewardBackend]:
    """Intrinsic-reward terms of the explorer: :class:`poel_core.reward.RewardTerm`."""


@hookspec
def poel_agents() -> Iterable[AgentBackend]:
    """Learning agents: ``factory(spec, config, device, seed)`` -> a :class:`poel_core.agent.Agent`.

    The record declares the agent's config ``presets``, the agent files it
    ships (``trained``) and, for an agent with an explorer, ``method``: how it
    builds its config from a :class:`poel_core.agent.MethodChoice`.
    """


@hookspec
def poel_speech() -> Iterable[SpeechBackend]:
    """Speech-to-text engines: ``transcribe(path, vocabulary=None) -> Purpose`` (:mod:`poel_core.speech`)."""


@hookspec
def poel_tasks() -> Iterable[TaskBackend]:
    """Tasks, chosen by name (``--task``): ``factory()`` -> a :class:`poel_core.task.Task`.

    Simulators build ``task.scene``; the paper's tabletop is the
    ``poel-task-tabletop`` package, a second task is one more package.
    """


@hookspec
def poel_commands(register: Callable[..., None]) -> None:
    """Add subcommands: call ``register(name, help, configure, run)``.

    ``configure(parser)`` adds arguments to an ``argparse`` parser and
    ``run(args) -> int`` runs the command; a name of two words (``goals
    render``) joins a group. A plugin that fails here is reported by ``poel
    plugins`` and the rest of the CLI keeps working.
    """


# --------------------------------------------------------------------------
# Run hooks: called by the training loop (poel run, every run of poel experiment)
# --------------------------------------------------------------------------


@hookspec
def poel_run_start(rundir: Any, config: Mapping[str, Any], step: int, resumed: bool) -> None:
    """Once per call of the run loop, when the run directory exists and a resumed run's state is restored.

    ``rundir`` is the run directory (``rundir.path``, ``rundir.write_json(name,
    data)``), ``config`` the run's resolved config, ``step`` the env step the
    loop continues from (0 for a new run), ``resumed`` whether it continues
    an earlier run. Example (write a file beside run.json)::

        @hookimpl
        def poel_run_start(rundir, step):
            rundir.write_json("started.json", {"step": step})
    """


@hookspec
def poel_step_fields(info: Mapping[str, Any], plan: Any) -> Mapping[str, Any] | None:
    """Extra replay fields for one env step, or None.

    Called after every reset (``info["t"] == 0``) and every agent step, with
    the environment's ``info`` (``ee_position`` (3,), ``object_positions``
    {name: (3,)}, ``labels``, ``state``, ``t``) and the episode's ``plan``
    (``plan.mode``: ``"explore"``, ``"achieve"`` ...). Every field must have
    the same shape at every step (the replay stores (T, ...) arrays); the
    fields of all implementations are merged. Example::

        @hookimpl
        def poel_step_fields(info):
            return {"ee_height": np.float32(info["ee_position"][2])}
    """


@hookspec
def poel_episode_end(summary: Mapping[str, float], step: int) -> Mapping[str, float] | None:
    """Numbers to log at the end of an episode, or None.

    ``summary`` holds the loop's own numbers for the episode (``episode/length``,
    ``episode/mode_<mode>`` ...), ``step`` the env step reached; the returned
    numbers are logged with them at the next logging step. Example::

        @hookimpl
        def poel_episode_end(summary):
            return {"episodes/long": float(summary["episode/length"] >= 50)}
    """


@hookspec
def poel_run_end(rundir: Any, step: int, result: Mapping[str, Any] | None) -> None:
    """When the loop returns (its steps reached, or ``run.time_limit``): after the final checkpoint.

    ``result`` is the final evaluation (``categories``, ``goals``) or None
    when the run has none. Not called when the loop stops with an error. Example::

        @hookimpl
        def poel_run_end(rundir, result):
            print("reaching:", (result or {}).get("categories", {}).get("reaching"))
    """


#: The hooks the training loop calls, in the order a run meets them.
RUN_HOOKS = ("poel_run_start", "poel_step_fields", "poel_episode_end", "poel_run_end")


HOOK_KINDS: dict[str, str] = {
    "poel_simulators": "simulator",
    "poel_detectors": "detector",
    "poel_interpreters": "interpreter",
    "poel_rewards": "reward",
    "poel_agents": "agent",
    "poel_speech": "speech",
    "poel_tasks": "task",
}
