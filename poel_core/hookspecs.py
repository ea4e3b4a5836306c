"""The hook specifications every POEL plugin implements a subset of.

A plugin is a module (or object) with functions marked ``@poel_core.hookimpl``
whose names match the specs below, exposed through an entry point in the
``poel`` group::

    [project.entry-points.poel]
    my_sim = "my_package.plugin"

Collection hooks return an iterable of typed backend records; the registry
collects them from every plugin, so one plugin may offer several backends
and several plugins may offer backends of one kind.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import pluggy

from .records import (
    AgentBackend,
    DetectorBackend,
    InterpreterBackend,
    RewardBackend,
    SimulatorBackend,
    SpeechBackend,
)

PROJECT = "poel"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def poel_simulators() -> Iterable[SimulatorBackend]:
    """Simulators that build the core's tabletop scene.

    The factory takes keyword options and returns an object that satisfies
    :class:`poel_core.simulator.Simulator`. Example::

        @hookimpl
        def poel_simulators():
            def make(**options):
                from .sim import MySim          # heavy import inside
                return MySim(**options)
            return [SimulatorBackend("mysim", make, "My physics engine",
                                     {"depth", "segmentation"})]
    """


@hookspec
def poel_detectors() -> Iterable[DetectorBackend]:
    """Object detectors.

    The factory returns an object with ``detect(frame, simulator=None) ->
    list[Detection]`` (see :class:`poel_core.detector.Detector`). Example::

        @hookimpl
        def poel_detectors():
            return [DetectorBackend("colour", ColourDetector, "HSV thresholds", {"3d"})]
    """


@hookspec
def poel_interpreters() -> Iterable[InterpreterBackend]:
    """Purpose interpreters.

    The factory returns an object with ``interpret(purpose, objects, image=None)
    -> Interpretation`` (see :class:`poel_core.interpreter.Interpreter`). Example::

        @hookimpl
        def poel_interpreters():
            return [InterpreterBackend("everything", Everything,
                                       "selects every object", {"text"})]
    """


@hookspec
def poel_rewards() -> Iterable[RewardBackend]:
    """Intrinsic-reward terms for the explorer.

    The factory returns an object satisfying :class:`poel_core.reward.RewardTerm`.
    Example::

        @hookimpl
        def poel_rewards():
            return [RewardBackend("curiosity", Curiosity, "prediction error", {"learned"})]
    """


@hookspec
def poel_agents() -> Iterable[AgentBackend]:
    """Learning agents. The factory takes ``(env_spec, config)`` keyword options.

    Example::

        @hookimpl
        def poel_agents():
            return [AgentBackend("random", RandomAgent, "uniform random actions")]
    """


@hookspec
def poel_speech() -> Iterable[SpeechBackend]:
    """Speech-to-text engines. The factory returns an object with
    ``transcribe(path, vocabulary=None) -> Purpose``. Example::

        @hookimpl
        def poel_speech():
            return [SpeechBackend("sphinx", Sphinx, "offline CMU Sphinx", {"offline"})]
    """


@hookspec
def poel_commands(register: Callable[..., None]) -> None:
    """Add subcommands to the ``poel`` CLI.

    Call ``register(name, help, configure, run)`` where ``configure(parser)``
    adds arguments to an ``argparse`` parser and ``run(args) -> int`` runs the
    command. A plugin that fails here is reported by ``poel plugins`` and the
    rest of the CLI keeps working. Example::

        @hookimpl
        def poel_commands(register):
            def configure(p):
                p.add_argument("--n", type=int, default=1)
            def run(args):
                print("hello" * args.n)
                return 0
            register("hello", "say hello", configure, run)
    """


HOOK_KINDS: dict[str, str] = {
    "poel_simulators": "simulator",
    "poel_detectors": "detector",
    "poel_interpreters": "interpreter",
    "poel_rewards": "reward",
    "poel_agents": "agent",
    "poel_speech": "speech",
}
