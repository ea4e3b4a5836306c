"""Entry point of the ``lexa`` agent plugin (torch is imported only when an agent is built)."""

from __future__ import annotations

from pathlib import Path

from poel_core import AgentBackend, hookimpl

from .method import with_method
from .presets import PRESETS

#: Trained agent files shipped with the plugin, by preset (``poel demo`` evaluates the cpu one). Made from
#: scratch by the 100,000-step LEXA run of docs/results.md and ``poel export-agent RUN -o <this path>``.
TRAINED = {"cpu": Path(__file__).parent / "data" / "lexa-cpu-pybullet.safetensors"}


def _make(spec, config, device: str = "cpu", seed: int = 0):
    from .agent import LexaAgent

    return LexaAgent(spec, config, device=device, seed=seed)



@hookimpl
def poel_agents():
    return [AgentBackend("lexa", _make, "LEXA: RSSM world model, disagreement explorer, goal achiever",
                         {"pixels", "state", "cuda"}, presets=PRESETS, trained=TRAINED, method=with_method)]


@hookimpl
def poel_commands(register):
    from .bench import configure, run

    register("bench agent", "time the LEXA update, imagination, a whole run; memory and replay size", configure, run)

    from . import curve

    register("bench curve", "learning curve of a run against a baseline run: PNG + JSON", curve.configure, curve.run)

    from . import probe

    register("probe", "a trained agent inside its world model: purpose heads vs true labels, imagined approach "
             "to the relevant objects, disagreement near and away from them", probe.configure, probe.run)

    from . import model_fit

    register("model-fit", "train a fresh world model on a run's data (with --set overrides) and measure whether it "
             "predicts a pushed cube's move on held-out episodes", model_fit.configure, model_fit.run)
