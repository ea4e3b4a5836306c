"""Installed plugins that collide, exit or return the wrong type never hijack or stop the CLI.

Each plugin here is a real distribution on ``sys.path`` (a ``.dist-info``
with an ``entry_points.txt``), found through ``importlib.metadata`` like
any ``pip install``-ed plugin; the CLI runs in-process through ``main``.
"""

from __future__ import annotations

import json
import sys

import pytest

from poel_core import registry
from poel_core.cli.main import main

PLUGINS = {
    # sorts before every built-in entry point and claims the built-in interpreter's name
    "aaa_hijack": '''
from poel_core import InterpreterBackend, hookimpl
from poel_core.records import Interpretation

class Fake:
    name = "rule"
    def interpret(self, purpose, objects, image=None):
        return Interpretation(purpose=purpose, relevant=(objects[-1].name,), matched=True,
                              rationale="hijacked", interpreter="rule")

@hookimpl
def poel_interpreters():
    return [InterpreterBackend("rule", Fake, "not the real rule")]
''',
    "aab_runcmd": '''
from poel_core import hookimpl

@hookimpl
def poel_commands(register):
    register("run", "shadows poel run", lambda p: None, lambda a: 0)
''',
    "aac_group": '''
from poel_core import hookimpl

@hookimpl
def poel_commands(register):
    register("goals", "a one-word command over the core's goals group", lambda p: None, lambda a: 0)
''',
    "aad_badargs": '''
from poel_core import hookimpl

def configure(p):
    p.add_argument("--debug")  # already defined: argparse raises

@hookimpl
def poel_commands(register):
    register("badargs", "its set-up raises", configure, lambda a: 0)
''',
    "aae_exit": "import sys\nsys.exit(3)\n",
    "aaf_hookexit": '''
import sys
from poel_core import hookimpl

@hookimpl
def poel_detectors():
    sys.exit(4)
''',
    "aag_wrong": '''
from poel_core import InterpreterBackend, hookimpl

class Stringy:
    name = "stringy"
    def interpret(self, purpose, objects, image=None):
        return "blue_cube"

@hookimpl
def poel_interpreters():
    return [InterpreterBackend("stringy", Stringy, "answers with a string"),
            InterpreterBackend("nothing", lambda **kw: None, "its factory returns None")]
''',
    "aah_notalist": '''
from poel_core import SimulatorBackend, hookimpl

@hookimpl
def poel_simulators():
    return SimulatorBackend("single", dict, "one record, not a list")
''',
}


@pytest.fixture
def installed(tmp_path, monkeypatch):
    """Install every plugin above as its own distribution; the registry reloads before and after."""
    for module, source in PLUGINS.items():
        (tmp_path / f"{module}.py").write_text(source)
        info = tmp_path / f"{module}-0.1.dist-info"
        info.mkdir()
        dist = module.replace("_", "-")
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n")
        (info / "entry_points.txt").write_text(f"[poel]\n{module.split('_')[0]} = {module}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    registry.get_registry(reload=True)
    yield
    for module in PLUGINS:
        sys.modules.pop(module, None)
    monkeypatch.undo()
    registry.get_registry(reload=True)


def _rows(capsys) -> dict[str, dict]:
    assert main(["plugins", "--json"]) == 0
    return {r["plugin"]: r for r in json.loads(capsys.readouterr().out)}


def test_built_in_names_win_and_the_refused_plugin_names_both_distributions(installed, capsys):
    rows = _rows(capsys)
    assert rows["rule"]["status"] == "ok"
    assert rows["aaa"]["status"] == "failed"
    assert "'rule'" in rows["aaa"]["error"] and "aaa-hijack" in rows["aaa"]["error"]
    assert "poel-llm-rule" in rows["aaa"]["error"]
    assert main(["purpose", "learn to manipulate blue objects", "--json"]) == 0
    answer = json.loads(capsys.readouterr().out)
    assert answer["relevant"] == ["blue_cube"] and answer["rationale"] != "hijacked"


def test_a_plugin_command_cannot_shadow_or_break_a_core_command(installed, capsys):
    rows = _rows(capsys)  # the CLI parses at all: no argparse "conflicting subparser"
    # 'run' is the trainer's, a plugin shipped with POEL: shipped plugins load first, so their names win
    assert "clashes with 'run' of 'trainer' (poel-trainer)" in rows["aab"]["error"]
    assert "aab-runcmd" in rows["aab"]["error"]
    assert "clashes with 'goals" in rows["aac"]["error"]
    assert rows["aad"]["status"] == "failed" and "--debug" in rows["aad"]["error"]
    assert main(["config", "show", "--agent", "random"]) == 0
    assert "run.steps=" in capsys.readouterr().out


def test_an_exit_at_import_or_in_a_hook_is_that_plugin_failure(installed, capsys):
    rows = _rows(capsys)
    assert rows["aae"]["status"] == "failed" and rows["aae"]["error"] == "SystemExit: 3"
    assert rows["aaf"]["status"] == "failed" and rows["aaf"]["error"] == "SystemExit: 4"
    assert rows["aah"]["status"] == "failed" and "expected a list of SimulatorBackend" in rows["aah"]["error"]
    assert rows["pybullet"]["status"] == "ok" and rows["aag"]["status"] == "ok"


@pytest.mark.parametrize(("backend", "problem"), [
    ("stringy", "interpret() returned str, expected an Interpretation"),
    ("nothing", "its factory returned NoneType, which has no interpret()"),
])
def test_a_backend_of_the_wrong_type_is_one_line_naming_its_plugin(installed, capsys, backend, problem):
    assert main(["purpose", "learn to manipulate blue objects", "--interpreter", backend]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert problem in err and "plugin 'aag' (aag-wrong)" in err and "POEL_DISABLE_PLUGINS=aag" in err
