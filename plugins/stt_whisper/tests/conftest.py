"""Shared fixtures: real espeak-ng audio and the real bundled tiny.en model, loaded once per session."""

from __future__ import annotations

import pytest
from poel_stt_speech.synth import require_tools, synthesize

from poel_core.errors import PoelError


@pytest.fixture(scope="session")
def say():
    """say(text, voice=Voice()) -> path of a 16 kHz WAV of the text; fails with an install hint without espeak-ng."""
    try:
        require_tools()
    except PoelError as exc:
        pytest.fail(f"{exc.message}: {exc.hint}", pytrace=False)
    return synthesize


@pytest.fixture(scope="session")
def whisper():
    """One scene-mode whisper backend for the session (the model loads once; later builds reuse it)."""
    from poel_core.registry import create

    stt = create("speech", "whisper")
    _ = stt.model
    return stt


def pytest_configure(config):
    # SpeechRecognition imports aifc and audioop, deprecated since Python 3.11 (it ships replacements for 3.13)
    config.addinivalue_line("filterwarnings", "ignore:'(aifc|audioop)' is deprecated:DeprecationWarning")
