"""Packaging metadata: SPDX licence strings, declared data folders, and a quiet wheel build that ships its data.

A deprecated licence table or a data folder missing from ``packages`` makes
setuptools print a screen of warnings per package on every install; these
checks keep ``make demo`` quiet as plugins are added.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import tomllib

ROOT = Path(__file__).resolve().parents[1]
PROJECTS = [ROOT / "pyproject.toml", *sorted(ROOT.glob("plugins/*/pyproject.toml"))]


def _load(path: Path) -> dict:
    return tomllib.loads(path.read_text())


def _build(src: Path, hook: str, dist: Path) -> tuple[Path, list[str]]:
    """Run a setuptools build hook in ``src``; the built file and every Python warning it raised.

    pip shows each UserWarning of a local project's build backend, so none may be raised.
    """
    code = ("import json, sys, warnings\n"
            "from setuptools import build_meta\n"
            "with warnings.catch_warnings(record=True) as caught:\n"
            "    warnings.simplefilter('always')\n"
            f"    name = build_meta.{hook}(sys.argv[1])\n"
            "print(json.dumps({'name': name, 'warnings': [str(w.message).strip().splitlines()[0] for w in caught]}))")
    done = subprocess.run([sys.executable, "-c", code, str(dist)], cwd=src, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    return dist / result["name"], result["warnings"]


@pytest.mark.parametrize("path", PROJECTS, ids=lambda p: p.parent.name)
def test_licence_is_an_spdx_string(path):
    data = _load(path)
    assert isinstance(data["project"]["license"], str), f"{path}: write license = \"MIT\" (an SPDX expression)"
    assert not [c for c in data["project"].get("classifiers", []) if c.startswith("License ::")]
    requires = data["build-system"]["requires"]
    assert any(r.replace(" ", "").startswith("setuptools>=") and int(r.split(">=")[1].split(".")[0]) >= 77
               for r in requires), f"{path}: SPDX licence strings need setuptools>=77"


@pytest.mark.parametrize("path", PROJECTS[1:], ids=lambda p: p.parent.name)
def test_every_folder_inside_a_package_is_declared(path):
    """A sub-folder with files (data, weights) must be in ``packages``, or setuptools warns and may drop it."""
    setuptools = _load(path).get("tool", {}).get("setuptools", {})
    packages = setuptools.get("packages")
    assert isinstance(packages, list), f"{path}: list the packages explicitly"
    assert setuptools.get("package-dir") == {"": "."}, f"{path}: set package-dir = {{\"\" = \".\"}} (quiet editables)"
    for pkg in packages:
        base = path.parent / pkg.replace(".", "/")
        for sub in base.iterdir():
            if sub.is_dir() and sub.name.isidentifier() and any(f.is_file() for f in sub.iterdir()):
                assert f"{pkg}.{sub.name}" in packages, f"{path}: add {pkg}.{sub.name} to packages"


@pytest.mark.parametrize(("plugin", "data"), [("agent_lexa", "poel_agent_lexa/data/lexa-cpu-pybullet.safetensors"),
                                              ("stt_speech", "poel_stt_speech/data/phrases.json")])
def test_wheel_builds_without_warnings_and_ships_its_data(tmp_path, plugin, data):
    src = tmp_path / plugin
    shutil.copytree(ROOT / "plugins" / plugin, src, ignore=shutil.ignore_patterns("*.egg-info", "tests", "build"))
    wheel, warned = _build(src, "build_wheel", tmp_path / "dist")
    assert warned == []
    with zipfile.ZipFile(wheel) as z:
        assert data in z.namelist()


def test_editable_build_is_quiet(tmp_path):
    """``pip install -e`` of a plugin: a plain .pth entry to the project folder, and no notice from setuptools."""
    src = tmp_path / "agent_random"
    shutil.copytree(ROOT / "plugins" / "agent_random", src, ignore=shutil.ignore_patterns("*.egg-info", "tests"))
    wheel, warned = _build(src, "build_editable", tmp_path / "dist")
    assert warned == []
    with zipfile.ZipFile(wheel) as z:
        pth = [n for n in z.namelist() if n.endswith(".pth")]
        assert len(pth) == 1 and z.read(pth[0]).decode().strip() == str(src.resolve())
