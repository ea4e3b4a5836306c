"""Speech synthesis for the tests and the benchmark: tools, caching, repeatability."""

from __future__ import annotations

import pytest
from poel_stt_speech import audio, synth

from poel_core.errors import MissingDependencyError


def test_missing_espeak_is_an_install_hint(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    with pytest.raises(MissingDependencyError, match="espeak-ng") as info:
        synth.require_tools()
    assert "apt-get install espeak-ng sox" in info.value.hint


def test_synthesis_is_cached_and_repeatable(tmp_path, monkeypatch, say):
    monkeypatch.setenv(synth.CACHE_ENV, str(tmp_path))
    first = say("lift the blue cube")
    assert first.parent == tmp_path
    stamp = first.stat().st_mtime_ns
    assert say("lift the blue cube") == first and first.stat().st_mtime_ns == stamp  # served from the cache
    bytes_once = first.read_bytes()
    first.unlink()
    assert say("lift the blue cube").read_bytes() == bytes_once  # sox -R: the same file on every run
    clip = audio.load(first)
    assert 1.0 < clip.seconds < 4.0 and clip.sound_seconds() > 0.5


def test_voices_differ(say):
    assert say("push the green cube") != say("push the green cube", synth.Voice(name="en-us"))
