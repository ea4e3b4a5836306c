"""The ``poel`` CLI: plugin listing, purpose, errors as one line with exit code 2."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from poel_core.cli import main

POEL = [sys.executable, "-m", "poel_core"]


def run(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([*POEL, *args], capture_output=True, text=True, env=env, timeout=120)


def test_plugins_json_lists_rule_ok(capsys):
    assert main(["plugins", "--json"]) == 0
    rows = {r["plugin"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["rule"]["status"] == "ok"
    assert rows["rule"]["distribution"] == "poel-llm-rule"
    assert {"kind": "interpreter", "name": "rule"}.items() <= rows["rule"]["backends"][0].items()


def test_plugins_table(capsys):
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    assert "interpreter:rule" in out and "status" in out


def test_purpose_blue_only(capsys):
    assert main(["purpose", "learn to manipulate blue objects", "--interpreter", "rule", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["relevant"] == ["blue_cube"] and out["matched"] and out["interpreter"] == "rule"


def test_purpose_with_given_objects(capsys):
    assert main(["purpose", "pick up the yellow ball", "--objects", "yellow_ball,red_cube", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["relevant"] == ["yellow_ball"]


def test_purpose_no_match_exit_2(capsys):
    assert main(["purpose", "learn to juggle", "--json"]) == 2  # bad input: exit 2, the README says so
    assert json.loads(capsys.readouterr().out)["matched"] is False


@pytest.mark.parametrize(
    "args,needle",
    [
        (["purpose", "x", "--interpreter", "rulez"], "unknown interpreter 'rulez'; choose one of:"),
        (["purpose"], "no purpose given"),
        (["nosuchcommand"], "invalid choice"),
        (["purpose", "x", "--option", "novalue"], "is not KEY=VALUE"),
        (["purpose", "x", "--objects", "missing.json"], "does not exist"),
    ],
)
def test_errors_one_line_exit_2(args, needle):
    res = run(*args)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], res.stderr
    assert "Traceback" not in res.stderr


def test_debug_shows_traceback():
    res = run("--debug", "purpose", "x", "--interpreter", "rulez")
    assert res.returncode == 2 and "Traceback" in res.stderr


def test_goals_list_json(capsys):
    assert main(["goals", "list", "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)) == 24


def _broken_dist(root: Path) -> None:
    """A real installed distribution (dist-info on sys.path) whose entry point raises on import."""
    (root / "poel_broken_mod.py").write_text("raise RuntimeError('this plugin is broken on purpose')\n")
    info = root / "poel_broken-0.0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: poel-broken\nVersion: 0.0.1\n")
    (info / "entry_points.txt").write_text(textwrap.dedent("""\
        [poel]
        broken = poel_broken_mod
    """))


def test_broken_plugin_reported_and_cli_keeps_working(tmp_path):
    _broken_dist(tmp_path)
    env = dict(os.environ, PYTHONPATH=str(tmp_path) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    res = run("plugins", "--json", env=env)
    assert res.returncode == 0, res.stderr
    rows = {r["plugin"]: r for r in json.loads(res.stdout)}
    assert rows["broken"]["status"] == "failed"
    assert rows["broken"]["distribution"] == "poel-broken"
    assert "broken on purpose" in rows["broken"]["error"]
    assert rows["rule"]["status"] == "ok"
    res = run("purpose", "learn to manipulate blue objects", "--json", env=env)
    assert res.returncode == 0 and json.loads(res.stdout)["relevant"] == ["blue_cube"]
    res = run("goals", "list", env=env)
    assert res.returncode == 0
    strict = run("plugins", env=dict(env, POEL_STRICT_PLUGINS="1"))
    assert strict.returncode == 2 and "broken on purpose" in strict.stderr
