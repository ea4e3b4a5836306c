"""The hook specifications every POEL plugin implements a subset of (``docs/plugins.md``: an example of each).

A plugin is a module with functions marked ``@poel_core.hookimpl``, exposed
through an entry point of the ``poel`` group. Collection hooks return
iterables of typed backend records. Run hooks (:data:`RUN_HOOKS`) are called
by the training loop: on installed plugins, and on a run's own callbacks
(objects with ``@hookimpl`` methods of the same names, registered for that
run only; the loop has no other extension mechanism). An implementation
takes only the arguments it needs.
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
    """Simulators: ``factory(scene=SCENE, **options)`` -> a :class:`poel_core.simulator.Simulator` (its conventions)."""


@hookspec
def poel_detectors() -> Iterable[DetectorBackend]:
    """Object detectors: ``detect(frame, simulator=None) -> list[Detection]`` (:mod:`poel_core.detector`)."""


@hookspec
def poel_interpreters() -> Iterable[InterpreterBackend]:
    """Purpose interpreters: ``interpret(purpose, objects, image=None) -> Interpretation`` (:mod:`.interpreter`)."""


@hookspec
def poel_rewards() -> Iterable[RewardBackend]:
    """Intrinsic-reward terms of the explorer: :class:`poel_core.reward.RewardTerm`."""


@hookspec
def poel_agents() -> Iterable[AgentBackend]:
    """Learning agents: ``factory(spec, config, device, seed)`` -> a :class:`poel_core.agent.Agent` (its record)."""


@hookspec
def poel_speech() -> Iterable[SpeechBackend]:
    """Speech-to-text engines: ``transcribe(path, vocabulary=None) -> Purpose`` (:mod:`poel_core.speech`)."""


@hookspec
def poel_tasks() -> Iterable[TaskBackend]:
    """Tasks, chosen by name (``--task``): ``factory()`` -> a :class:`poel_core.task.Task`, whose scene sims build."""


@hookspec
def poel_commands(register: Callable[..., None]) -> None:
    """Add subcommands: ``register(name, help, configure(parser), run(args) -> int)``; ``goals render`` joins a group.

    A plugin that fails here is listed by ``poel plugins``; the rest of the CLI keeps working.
    """


# ------------------------------------------------------------------ run hooks: called by the training loop


@hookspec
def poel_run_start(rundir: Any, config: Mapping[str, Any], step: int, resumed: bool) -> None:
    """Once per call of the loop, a resumed run's state restored; ``step``: where it continues (0: new). Example::

        @hookimpl
        def poel_run_start(rundir, step):
            rundir.write_json("started.json", {"step": step})
    """


@hookspec
def poel_step_fields(info: Mapping[str, Any], plan: Any) -> Mapping[str, Any] | None:
    """Extra replay fields for one env step, or None.

    After every reset (``info["t"] == 0``) and agent step, with the env's ``info`` (``ee_position`` (3,),
    ``object_positions`` {name: (3,)}, ``labels``, ``state``, ``t``) and the ``plan``; one shape every step. Example::

        @hookimpl
        def poel_step_fields(info):
            return {"ee_height": np.float32(info["ee_position"][2])}
    """


@hookspec
def poel_episode_end(summary: Mapping[str, float], step: int) -> Mapping[str, float] | None:
    """Numbers to log at an episode's end with the loop's own ``summary`` (``episode/length`` ...), or None. Example::

        @hookimpl
        def poel_episode_end(summary):
            return {"episodes/long": float(summary["episode/length"] >= 50)}
    """


@hookspec
def poel_run_end(rundir: Any, step: int, result: Mapping[str, Any] | None) -> None:
    """After the final checkpoint (steps or ``run.time_limit`` reached; not after an error), with the final
    evaluation or None. Example::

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
