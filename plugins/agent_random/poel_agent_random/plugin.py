"""Entry point of the ``random`` agent plugin."""

from __future__ import annotations

from poel_core import AgentBackend, hookimpl

from .agent import PRESETS, _factory


@hookimpl
def poel_agents():
    return [AgentBackend("random", _factory, "uniform random actions (the baseline)", {"baseline"}, presets=PRESETS)]
