"""Method presets, run callbacks and the purpose pipeline of ``poel run``."""

from __future__ import annotations

import json

import numpy as np
import pytest
from poel_trainer.launch import LaunchSpec, launch
from poel_trainer.methods import METHODS, FocusMetrics, InitialPositions, resolve

from poel_core.errors import ConfigError, PoelError

CUBES = ("red_cube", "green_cube", "blue_cube")


@pytest.mark.parametrize(
    "method,terms,init",
    [
        ("lexa", {"disagreement"}, "home"),
        ("alan", {"disagreement", "env_change"}, "near_detected"),
        ("poel", {"disagreement", "purpose_proximity", "purpose_lifting"}, "near_relevant"),
        ("poel_rewards_only", {"disagreement", "purpose_proximity", "purpose_lifting"}, "home"),
        ("poel_starts_only", {"disagreement"}, "near_relevant"),
    ],
)
def test_method_presets_assemble_terms_and_starts(method, terms, init):
    cfg = resolve("lexa", "smoke", method)
    rewards = cfg["agent"]["explorer"]["rewards"]
    assert set(rewards) == terms and set(rewards.values()) == {1.0}  # equal weights, as in the paper
    assert cfg["env"]["init"] == init
    assert cfg["method"]["name"] == method


def test_the_agent_builds_its_config_from_the_method(monkeypatch):
    """The trainer hands the method to the agent's record and keeps out of the agent's section."""
    from poel_trainer.run.config import base_config

    import poel_core.registry as registry_module
    from poel_core import AgentBackend, hookimpl
    from poel_core.agent import MethodChoice

    received: list[MethodChoice] = []

    def method(config, choice):
        received.append(choice)
        return config | {"agent": {"terms": sorted(choice.rewards)}}

    presets = {"smoke": base_config("smoke")}

    class Plugin:
        @hookimpl
        def poel_agents(self):
            return [AgentBackend("builds", dict, "builds its own config", presets=presets, method=method),
                    AgentBackend("keeps", dict, "no explorer", presets=presets)]

    registry = registry_module.Registry().load_entry_points()
    assert registry.add_plugin(Plugin(), "method-test")
    monkeypatch.setattr(registry_module, "_REGISTRY", registry)
    cfg = resolve("builds", "smoke", "poel", purpose="learn to lift the blue cube")
    assert received == [MethodChoice("poel", dict(METHODS["poel"].rewards), "near_relevant")]
    assert cfg["agent"] == {"terms": ["disagreement", "purpose_lifting", "purpose_proximity"]}
    assert cfg["env"]["init"] == "near_relevant" and cfg["method"]["name"] == "poel"
    kept = resolve("keeps", "smoke", "poel", purpose="learn to lift the blue cube")
    assert kept["agent"] == {} and kept["env"]["init"] == "near_relevant"  # the start applies, the config is kept


def test_weights_are_config_keys():
    cfg = resolve("lexa", "smoke", "poel", ["agent.explorer.rewards.purpose_lifting=0.5"])
    assert cfg["agent"]["explorer"]["rewards"]["purpose_lifting"] == 0.5


def test_unknown_method():
    with pytest.raises(ConfigError, match="unknown method 'plan2explore'"):
        resolve("lexa", "smoke", "plan2explore")


def test_every_method_is_documented():
    import poel_trainer.methods as methods

    assert set(METHODS) == {"lexa", "alan", "poel", "poel_rewards_only", "poel_starts_only"}
    assert all(m.description for m in METHODS.values())
    assert all(f"``{name}``" in methods.__doc__ for name in METHODS)  # the module's method table


def test_ablations_keep_one_of_poels_changes_each():
    poel, lexa = METHODS["poel"], METHODS["lexa"]
    rewards_only, starts_only = METHODS["poel_rewards_only"], METHODS["poel_starts_only"]
    assert (rewards_only.rewards, rewards_only.init) == (poel.rewards, lexa.init)
    assert (starts_only.rewards, starts_only.init) == (lexa.rewards, poel.init)
    assert rewards_only.purpose and starts_only.purpose  # both select objects from a purpose


@pytest.mark.parametrize("method", ["poel_rewards_only", "poel_starts_only"])
def test_ablations_need_a_purpose(tmp_path, method):
    spec = LaunchSpec(sim="pybullet", agent="random", preset="smoke", method=method, logdir=str(tmp_path / "r"))
    with pytest.raises(ConfigError, match="needs a purpose"):
        launch(spec, log=lambda s: None)


def test_rewards_only_run_keeps_the_purpose_but_starts_from_home(tmp_path):
    spec = LaunchSpec(sim="pybullet", agent="lexa", preset="smoke", method="poel_rewards_only", steps=40,
                      purpose="learn to manipulate blue objects", logdir=str(tmp_path / "run"), progress=False)
    launch(spec, log=lambda s: None)
    cfg = json.loads((tmp_path / "run" / "run.json").read_text())["config"]
    assert cfg["method"]["name"] == "poel_rewards_only" and cfg["method"]["relevant"] == ["blue_cube"]
    assert cfg["env"]["init"] == "home"
    assert set(cfg["agent"]["explorer"]["rewards"]) == {"disagreement", "purpose_proximity", "purpose_lifting"}


def _info(t, ee, objects, lifted=()):
    return {"t": t, "ee_position": np.array(ee), "object_positions": {n: np.array(p) for n, p in objects.items()},
            "labels": {n: {"proximity": bool(np.linalg.norm(np.array(ee) - np.array(p)) <= 0.15),
                           "lifting": n in lifted} for n, p in objects.items()}}


class _Plan:
    def __init__(self, mode):
        self.mode = mode


OBJ = {"red_cube": (0.68, 0.0, 0.025), "green_cube": (0.5, 0.15, 0.025), "blue_cube": (0.5, -0.15, 0.025)}


def test_initial_positions_follow_the_episode_start():
    cb = InitialPositions(CUBES)
    first = cb.poel_step_fields(info=_info(0, (0, 0, 0.5), OBJ))["initial_positions"]
    moved = dict(OBJ, blue_cube=(0.6, -0.1, 0.1))
    later = cb.poel_step_fields(info=_info(5, (0, 0, 0.5), moved))["initial_positions"]
    assert later.shape == (3, 3) and np.allclose(later, first)
    again = cb.poel_step_fields(info=_info(0, (0, 0, 0.5), moved))["initial_positions"]
    assert np.allclose(again[2], (0.6, -0.1, 0.1))


def test_focus_metrics_count_explorer_steps_only():
    cb = FocusMetrics(CUBES)
    cb.poel_step_fields(_info(0, (0.5, -0.15, 0.1), OBJ), _Plan("explore"))
    cb.poel_step_fields(_info(1, (0.5, -0.15, 0.1), OBJ), _Plan("explore"))  # near blue
    cb.poel_step_fields(_info(2, (0.0, 0.0, 0.8), OBJ), _Plan("explore"))  # near nothing
    cb.poel_step_fields(_info(3, (0.5, -0.15, 0.05), OBJ, lifted=("blue_cube",)), _Plan("explore"))  # lift starts
    cb.poel_step_fields(_info(4, (0.5, -0.15, 0.05), OBJ, lifted=("blue_cube",)), _Plan("achieve"))  # not counted
    out = cb.poel_episode_end()
    assert out["focus/blue_cube/near"] == pytest.approx(2 / 3)
    assert out["focus/red_cube/near"] == 0.0
    assert out["focus/blue_cube/touch"] == pytest.approx(1 / 3)
    assert out["focus/blue_cube/lifts"] == 1.0
    assert out["focus/explorer_steps"] == 3


def test_purpose_that_selects_nothing_stops_the_run(tmp_path):
    spec = LaunchSpec(sim="pybullet", agent="random", preset="smoke", method="poel",
                      purpose="learn to juggle flaming torches", logdir=str(tmp_path / "run"), progress=False)
    with pytest.raises(PoelError) as err:
        launch(spec, log=lambda s: None)
    assert "selects none of the detected objects" in err.value.message
    assert "blue_cube" in err.value.message  # it lists what was detected
    assert not (tmp_path / "run").exists()  # nothing was started


def test_poel_needs_a_purpose(tmp_path):
    spec = LaunchSpec(sim="pybullet", agent="random", preset="smoke", method="poel", logdir=str(tmp_path / "r"))
    with pytest.raises(ConfigError, match="needs a purpose"):
        launch(spec, log=lambda s: None)


def test_poel_run_saves_interpretation_and_starts_near_relevant(tmp_path):
    logs: list[str] = []
    spec = LaunchSpec(sim="pybullet", agent="random", preset="smoke", method="poel", steps=40,
                      purpose="learn to manipulate blue objects", logdir=str(tmp_path / "run"), progress=False)
    launch(spec, log=logs.append)
    saved = json.loads((tmp_path / "run" / "purpose.json").read_text())
    assert saved["interpretation"]["relevant"] == ["blue_cube"]
    assert {d["label"] for d in saved["detections"]} >= set(CUBES)
    cfg = json.loads((tmp_path / "run" / "run.json").read_text())["config"]
    assert cfg["method"]["relevant"] == ["blue_cube"] and cfg["env"]["init"] == "near_relevant"
    assert any("relevant: blue_cube" in line for line in logs)
    rows = [json.loads(line) for line in (tmp_path / "run" / "metrics.jsonl").read_text().splitlines()]
    assert any("focus/blue_cube/near" in r for r in rows)


def test_spoken_purpose_runs_the_pipeline(tmp_path):
    """--purpose-audio: real espeak-ng speech -> sphinx -> rule interpreter -> a POEL run."""
    from poel_stt_speech.synth import require_tools, synthesize

    require_tools()  # fails with an install hint when espeak-ng or sox is missing
    wav = synthesize("learn to manipulate blue objects", directory=tmp_path)
    spec = LaunchSpec(sim="pybullet", agent="random", preset="smoke", method="poel", steps=40,
                      purpose_audio=str(wav), speech="sphinx", logdir=str(tmp_path / "run"), progress=False)
    launch(spec, log=lambda s: None)
    saved = json.loads((tmp_path / "run" / "purpose.json").read_text())
    assert saved["source"] == "speech" and "blue" in saved["purpose"]
    assert saved["interpretation"]["relevant"] == ["blue_cube"]
