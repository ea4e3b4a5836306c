"""Entry point of the ``lexa`` agent plugin (torch is imported only when an agent is built)."""

from __future__ import annotations

from poel_core import AgentBackend, hookimpl

from .presets import PRESETS


def _make(spec, config, device: str = "cpu", seed: int = 0):
    from .agent import LexaAgent

    return LexaAgent(spec, config, device=device, seed=seed)


_make.presets = PRESETS  # type: ignore[attr-defined]


@hookimpl
def poel_agents():
    return [AgentBackend("lexa", _make, "LEXA: RSSM world model, disagreement explorer, goal achiever",
                         {"pixels", "state", "cuda"})]


@hookimpl
def poel_commands(register):
    from .bench import configure, run

    register("bench agent", "time the LEXA update, imagination, a whole run; memory and replay size", configure, run)

    from . import curve

    register("bench curve", "learning curve of a run against a baseline run: PNG + JSON", curve.configure, curve.run)
