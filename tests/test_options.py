"""The option channel: declared backend options, ``--set sim.KEY=V`` checked and delivered, saved in run.json."""

from __future__ import annotations

import json
import types

import pytest
from poel_trainer.launch import LaunchSpec, launch
from poel_trainer.methods import resolve

from poel_core import SimulatorBackend, SpeechBackend, hookimpl
from poel_core.cli.main import main
from poel_core.errors import ConfigError
from poel_core.options import resolve as resolve_options
from poel_core.options import resolve_all, split
from poel_core.records import Option
from poel_core.registry import Registry

QUICK = ["run.eval_goals=[\"posture_home\"]"]


def _record(*options: Option) -> SimulatorBackend:
    return SimulatorBackend("toy", dict, "a simulator that returns its options", {"depth"}, options)


# ---------------------------------------------------------------- the record
@pytest.mark.parametrize("kind,raw,value", [(int, "3", 3), (int, 4.0, 4), (float, "0.5", 0.5), (bool, "on", True),
                                            (bool, False, False), (str, 7, "7")])
def test_option_parses_to_its_type(kind, raw, value):
    parsed = Option("x", kind).parse(raw)
    assert parsed == value and type(parsed) is kind


@pytest.mark.parametrize("opt,raw,match", [
    (Option("n", int), "2.5", "n expects a whole number"),
    (Option("n", int), "many", "n expects a whole number"),
    (Option("f", float), "inf", "f expects a number"),
    (Option("b", bool), "maybe", "b expects true or false"),
    (Option("v", str, "a", choices=("a", "b")), "c", "choose one of: a, b"),
])
def test_option_refuses_bad_values(opt, raw, match):
    with pytest.raises(ValueError, match=match):
        opt.parse(raw)


def test_option_declarations_are_checked():
    with pytest.raises(ValueError, match="must be a Python identifier"):
        Option("not-an-identifier")
    with pytest.raises(ValueError, match="type must be str, int, float or bool"):
        Option("x", list)
    with pytest.raises(ValueError, match="choose one of"):
        Option("x", str, "c", choices=("a", "b"))  # a default outside the choices
    with pytest.raises(ValueError, match="declares option 'x' twice"):
        _record(Option("x"), Option("x", int))
    with pytest.raises(TypeError, match="must be Option records"):
        _record({"name": "x"})  # type: ignore[arg-type]
    assert Option("x", float, 1).default == 1.0 and isinstance(Option("x", float, 1).default, float)


# ---------------------------------------------------------------- --set items
def test_split_separates_backend_options_from_config_keys():
    sets, rest = split(["sim.visual=full", "run.steps=5", "interpreter.model=a=b.gguf", "agent.x.y=1"])
    assert sets == {"sim": {"visual": "full"}, "interpreter": {"model": "a=b.gguf"}}
    assert rest == ["run.steps=5", "agent.x.y=1"]
    with pytest.raises(ConfigError, match="is not sim.KEY=VALUE"):
        split(["sim.visual"])


def test_resolve_checks_names_and_types_and_reads_declared_environment():
    rec = _record(Option("model", str, None, "weights", env="TOY_MODEL"), Option("steps", int, 10))
    assert resolve_options(rec, {"steps": "3"}, "sim", env={}) == {"steps": 3}
    assert resolve_options(rec, {}, "sim", env={"TOY_MODEL": "w.bin"}) == {"model": "w.bin"}
    assert resolve_options(rec, {"model": "given"}, "sim", env={"TOY_MODEL": "w.bin"}) == {"model": "given"}
    with pytest.raises(ConfigError) as err:
        resolve_options(rec, {"stpes": "3"}, "sim", env={})
    assert err.value.message == "simulator 'toy' has no option 'stpes'"
    assert err.value.hint.startswith("did you mean sim.steps? choose one of: model, steps")
    with pytest.raises(ConfigError, match="sim.steps expects a whole number, got 'x'"):
        resolve_options(rec, {"steps": "x"}, "sim", env={})
    with pytest.raises(ConfigError, match="takes no options"):
        resolve_options(_record(), {"a": "1"}, "sim", env={})


def test_resolve_all_merges_saved_options_and_refuses_sections_without_a_backend():
    reg = Registry(strict=False)
    plugin = types.ModuleType("toy_plugin")
    plugin.poel_simulators = hookimpl(lambda: [_record(Option("steps", int, 10), Option("mode", str, "a"))])
    plugin.poel_speech = hookimpl(lambda: [SpeechBackend("ear", dict, "hears nothing")])
    assert reg.add_plugin(plugin, "toy")
    out = resolve_all({"sim": {"steps": "4"}}, {"sim": "toy", "speech": "ear"}, reg, saved={"sim": {"mode": "b"}})
    assert out == {"sim": {"mode": "b", "steps": 4}, "speech": {}}
    with pytest.raises(ConfigError, match="--set detector.\\* has no detector to go to"):
        resolve_all({"detector": {"x": "1"}}, {"sim": "toy"}, reg)
    assert resolve_all({}, {"speech": "not_installed"}, reg) == {"speech": {}}  # unused: no lookup error


# ---------------------------------------------------------------- the CLI
def test_plugins_lists_declared_options(capsys):
    assert main(["plugins", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    backends = {(b["kind"], b["name"]): b for r in rows for b in r["backends"]}
    visual = {o["name"]: o for o in backends[("simulator", "pybullet")]["options"]}["visual"]
    assert visual == {"name": "visual", "type": "str", "default": "lowpoly", "choices": ["lowpoly", "full"],
                      "env": "", "help": visual["help"]} and visual["help"]
    model = {o["name"]: o for o in backends[("interpreter", "llava")]["options"]}["model"]
    assert model["env"] == "POEL_LLAVA_MODEL" and model["default"] is None
    assert main(["plugins"]) == 0
    listing = capsys.readouterr().out
    assert "sim.solver_iterations" in listing and "interpreter.mmproj" in listing
    assert "agent.explorer.reward_options.purpose_proximity.soft" in listing


@pytest.mark.parametrize("argv,message", [
    (["run", "--set", "sim.solver_iteration=3"], "simulator 'pybullet' has no option 'solver_iteration'"),
    (["run", "--set", "sim.visual=wireframe"], "sim.visual is 'wireframe'; choose one of: lowpoly, full"),
    (["run", "--set", "detector.min_pixels=some"], "detector.min_pixels expects a whole number"),
    (["run", "--set", "interpreter.model=x.gguf"], "interpreter 'rule' takes no options"),
    (["experiment", "--dry-run", "--set", "sim.visual=wireframe"], "choose one of: lowpoly, full"),
    (["purpose", "lift it", "--set", "run.steps=3"], "'run.steps=3' is not a backend option"),
])
def test_bad_options_are_one_line_errors(argv, message, tmp_path, capsys):
    logdir = tmp_path / "run"
    assert main(argv + ["--logdir", str(logdir)] if argv[0] == "run" else argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and message in err[0]
    assert not logdir.exists()  # refused before any work


def test_run_delivers_options_saves_them_and_reuses_them(tmp_path, monkeypatch):
    """sim and detector options reach the factories, run.json keeps them, --resume and poel eval reuse them."""
    import poel_trainer.run.loop as loop

    import poel_core.registry as registry_module

    built: list[tuple[str, str, dict]] = []
    real_create = registry_module.Registry.create

    def spy(self, kind, name, **options):
        built.append((kind, name, options))
        return real_create(self, kind, name, **options)

    monkeypatch.setattr(registry_module.Registry, "create", spy)
    logdir = tmp_path / "run"
    sets = ["sim.solver_iterations=40", "detector.min_pixels=2", *QUICK]
    spec = LaunchSpec(sim="pybullet", agent="random", preset="smoke", method="alan", steps=40,
                      logdir=str(logdir), overrides=sets, progress=False)
    launch(spec, log=lambda s: None)
    sims = [o for k, _, o in built if k == "simulator"]
    assert sims and all(o.get("solver_iterations") == 40 for o in sims)  # the pipeline's and the env's
    assert [o for k, _, o in built if k == "detector"] == [{"min_pixels": 2}]
    meta = json.loads((logdir / "run.json").read_text())
    assert meta["options"] == {"sim": {"solver_iterations": 40}, "detector": {"min_pixels": 2}}
    assert "sim" not in meta["config"]  # options are not config keys

    built.clear()
    launch(LaunchSpec(sim="pybullet", agent="random", preset="smoke", method="alan", steps=60, logdir=str(logdir),
                      overrides=QUICK, resume=True, progress=False), log=lambda s: None)  # options from run.json
    assert all(o.get("solver_iterations") == 40 for k, _, o in built if k == "simulator")
    with pytest.raises(ConfigError, match="options.sim.solver_iterations: 40 -> 30"):
        launch(LaunchSpec(sim="pybullet", agent="random", preset="smoke", method="alan", steps=80,
                          logdir=str(logdir), overrides=["sim.solver_iterations=30", *QUICK], resume=True,
                          progress=False), log=lambda s: None)

    built.clear()
    loop.evaluate_run(logdir)
    sims = [o for k, _, o in built if k == "simulator"]
    assert len(sims) == 1 and sims[0]["solver_iterations"] == 40  # poel eval builds the run's simulator
    built.clear()
    assert main(["eval", str(logdir), "--set", "sim.solver_iterations=20", "--json"]) == 0
    assert [o["solver_iterations"] for k, _, o in built if k == "simulator"] == [20]
    assert main(["eval", str(logdir), "--set", "detector.min_pixels=3"]) == 2  # eval builds no detector
    assert main(["eval", str(logdir), "--set", "run.eval_episodes=3"]) == 2  # nor takes config keys


def test_run_without_options_writes_the_run_json_it_always_did(tmp_path):
    logdir = tmp_path / "run"
    launch(LaunchSpec(sim="pybullet", agent="random", preset="smoke", steps=40, logdir=str(logdir),
                      overrides=QUICK, progress=False), log=lambda s: None)
    assert set(json.loads((logdir / "run.json").read_text())) == {"sim", "agent", "task", "seed", "config"}


# ---------------------------------------------------------------- reward options (agent config)
def test_purpose_heads_take_their_declared_defaults():
    from poel_reward_objects.plugin import HEAD_OPTIONS

    cfg = resolve("lexa", "cpu", "poel")
    units = min(int(cfg["agent"]["model"]["units"]), 256)
    declared = {o.name: o.default for o in HEAD_OPTIONS}
    assert declared == {"soft": False, "balance": 10.0}
    for term in ("purpose_proximity", "purpose_lifting"):
        assert cfg["agent"]["explorer"]["reward_options"][term] == {"units": units, "layers": 2, **declared}
    assert "env_change" not in cfg["agent"]["explorer"]["reward_options"]  # not a term of POEL
    soft = resolve("lexa", "cpu", "poel", ["agent.explorer.reward_options.purpose_proximity.soft=true"])
    assert soft["agent"]["explorer"]["reward_options"]["purpose_proximity"]["soft"] is True
    assert soft["agent"]["explorer"]["reward_options"]["purpose_lifting"]["soft"] is False
