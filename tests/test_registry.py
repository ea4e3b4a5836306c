"""Registry: loading, failures kept, duplicates refused, misspelled hooks, lookup errors."""

from __future__ import annotations

import types

import pytest

from poel_core import InterpreterBackend, SimulatorBackend, hookimpl
from poel_core.errors import PluginLoadError, UnknownBackendError
from poel_core.registry import Registry


def _plugin(**hooks):
    """A plugin module (compared by identity, as real plugin modules are)."""
    module = types.ModuleType("fake_plugin")
    for k, v in hooks.items():
        setattr(module, k, hookimpl(v))
    return module


class _Sim(dict):
    """A stand-in simulator: keeps its options, and has the render() every simulator needs."""

    def render(self, **kwargs):
        return None


def _sims(*names):
    return lambda: [SimulatorBackend(n, _Sim, f"sim {n}") for n in names]


def test_lookup_by_kind_and_name():
    reg = Registry(strict=False)
    assert reg.add_plugin(_plugin(poel_simulators=_sims("mujoco", "pybullet")), "sims")
    assert reg.names("simulator") == ["mujoco", "pybullet"]
    assert reg.get("simulator", "mujoco").description == "sim mujoco"
    assert reg.plugin_of("simulator", "pybullet") == "sims"
    assert reg.create("simulator", "mujoco", a=1) == {"a": 1}


def test_unknown_name_lists_choices():
    reg = Registry(strict=False)
    reg.add_plugin(_plugin(poel_simulators=_sims("mujoco", "pybullet")), "sims")
    with pytest.raises(UnknownBackendError) as err:
        reg.get("simulator", "mujuco")
    assert err.value.message == "unknown simulator 'mujuco'; choose one of: mujoco, pybullet"


def test_unknown_kind():
    with pytest.raises(UnknownBackendError, match="unknown plugin kind 'simulater'"):
        Registry(strict=False).names("simulater")


def test_duplicate_backend_refused_and_rolled_back():
    reg = Registry(strict=False)
    assert reg.add_plugin(_plugin(poel_simulators=_sims("pybullet")), "first")
    both = _plugin(poel_simulators=_sims("pybullet"),
                   poel_interpreters=lambda: [InterpreterBackend("other", dict, "x")])
    assert not reg.add_plugin(both, "second")
    assert reg.plugin_of("simulator", "pybullet") == "first"
    assert reg.names("interpreter") == []  # nothing of the failed plugin stays
    assert reg.failures[0].plugin == "second"
    assert "already registered by plugin 'first'" in reg.failures[0].error


def test_misspelled_hook_detected():
    reg = Registry(strict=False)
    typo = _plugin(poel_simulator=_sims("x"))  # missing the trailing 's'
    assert not reg.add_plugin(typo, "typo")
    assert "poel_simulator" in reg.failures[0].error
    # a good plugin registered afterwards still loads
    assert reg.add_plugin(_plugin(poel_simulators=_sims("ok")), "good")
    assert reg.names("simulator") == ["ok"]


def test_strict_mode_reraises():
    reg = Registry(strict=True)
    with pytest.raises(PluginLoadError, match="typo"):
        reg.add_plugin(_plugin(poel_simulator=_sims("x")), "typo")


def test_hook_returning_wrong_type_fails_cleanly():
    reg = Registry(strict=False)
    assert not reg.add_plugin(_plugin(poel_simulators=lambda: ["not a record"]), "bad")
    assert "expected SimulatorBackend" in reg.failures[0].error


def test_duplicate_command_refused():
    def cmds(register):
        register("hello", "h", lambda p: None, lambda a: 0)

    reg = Registry(strict=False)
    assert reg.add_plugin(_plugin(poel_commands=cmds), "a")
    assert not reg.add_plugin(_plugin(poel_commands=cmds), "b")
    assert reg.commands["hello"].plugin == "a"


def test_backend_name_validated():
    with pytest.raises(ValueError, match="identifier"):
        SimulatorBackend("bad name!", dict, "x")


def test_entry_points_allow_and_block(monkeypatch):
    monkeypatch.setenv("POEL_PLUGINS", "rule")
    assert set(Registry(strict=False).load_entry_points().plugins) == {"rule"}
    monkeypatch.delenv("POEL_PLUGINS")
    monkeypatch.setenv("POEL_DISABLE_PLUGINS", "rule")
    reg = Registry(strict=False).load_entry_points()
    assert "rule" not in reg.plugins and "rule" not in reg.names("interpreter")


def test_describe_rows():
    reg = Registry(strict=False)
    reg.add_plugin(_plugin(poel_simulators=_sims("s")), "sims", "poel-sims", "1.2")
    reg.add_plugin(_plugin(poel_simulator=_sims("x")), "typo", "poel-typo", "0.1")
    rows = {r["plugin"]: r for r in reg.describe()}
    assert rows["sims"]["status"] == "ok" and rows["sims"]["version"] == "1.2"
    assert rows["sims"]["backends"][0] == {"kind": "simulator", "name": "s", "description": "sim s",
                                          "capabilities": [], "options": []}
    assert rows["typo"]["status"] == "failed" and rows["typo"]["error"]
