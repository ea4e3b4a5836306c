"""vosk: usable only on a local model, with errors that name the option and the variable."""

from __future__ import annotations

import importlib.util

import pytest

from poel_core.errors import ConfigError, MissingDependencyError, PoelError
from poel_core.registry import create


@pytest.mark.parametrize("name,env", [("vosk", "POEL_VOSK_MODEL")])
def test_no_model_names_the_option_and_the_variable(monkeypatch, name, env):
    monkeypatch.delenv(env, raising=False)
    with pytest.raises(ConfigError) as info:
        create("speech", name)
    assert "needs a local model" in info.value.message
    assert env in info.value.hint and "model=" in info.value.hint and "--speech sphinx" in info.value.hint


@pytest.mark.parametrize("name,env", [("vosk", "POEL_VOSK_MODEL")])
def test_a_missing_model_path_is_refused(monkeypatch, tmp_path, name, env):
    monkeypatch.setenv(env, str(tmp_path / "missing"))
    with pytest.raises(ConfigError, match="does not exist"):
        create("speech", name)
    with pytest.raises(ConfigError, match="unknown speech mode"):
        create("speech", name, model=str(tmp_path), mode="dictation")


@pytest.mark.parametrize("name,package", [("vosk", "vosk")])
def test_a_model_without_its_engine_asks_for_the_package(tmp_path, say, name, package):
    stt = create("speech", name, model=str(tmp_path))  # a directory: the vosk layout
    if importlib.util.find_spec(package) is None:
        with pytest.raises(MissingDependencyError, match=package):
            stt.transcribe(say("lift the blue cube"))
    else:  # the engine is installed: an empty directory is still not a model
        with pytest.raises((PoelError, RuntimeError, OSError, ValueError)):
            stt.transcribe(say("lift the blue cube"))
