"""The ``vosk`` backend: an engine whose model files the user provides.

No Vosk model is on PyPI, so the backend takes a local path (option
``model``, or ``POEL_VOSK_MODEL`` so that ``poel purpose --audio`` and
``poel run`` pick it up) and fails with a message naming both when none is
given. ``scene`` mode gives Vosk the scene's words as its recognition
grammar. (Whisper, whose tiny.en model does ship as a wheel, is the
``poel-stt-whisper`` package.)
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import ConfigError, MissingDependencyError, PoelError
from poel_core.records import Purpose
from poel_core.speech import scene_vocabulary

from . import audio as audio_io
from .grammar import grammar_words, lexicon
from .sphinx import MODES

VOSK_ENV = "POEL_VOSK_MODEL"


def model_path(engine: str, given: str | os.PathLike[str] | None, env: str, what: str) -> Path:
    """The user's model path from the option or the environment; a PoelError naming both when absent."""
    raw = given or os.environ.get(env)
    if not raw:
        raise ConfigError(
            f"the {engine} speech backend needs a local model ({what}) and none was given",
            f"set {env}=/path/to/model, or pass the option model=/path/to/model "
            f"(poel listen --speech {engine} --model PATH); the offline default is --speech sphinx",
        )
    path = Path(raw).expanduser()
    if not path.exists():
        raise ConfigError(f"{engine} model {str(path)!r} does not exist",
                          f"point model= or {env} at {what}")
    return path


def _check_mode(mode: str) -> str:
    if mode not in MODES:
        raise ConfigError(f"unknown speech mode {mode!r}", f"choose one of: {', '.join(MODES)}")
    return mode


def _words(vocabulary: Sequence[str] | None) -> list[str]:
    vocab = list(vocabulary) if vocabulary else scene_vocabulary(DEFAULT_SCENE.objects)
    return sorted(grammar_words(lexicon(vocab)))


def _nothing(source: str, engine: str) -> PoelError:
    return PoelError(f"no purpose recognised in {source} ({engine})", "speak a purpose such as 'pick up the red cube'")


class VoskSpeech:
    """Vosk (Kaldi) on a local model directory; scene mode restricts it to the scene's words."""

    name = "vosk"

    def __init__(self, model: str | None = None, mode: str = "scene") -> None:
        self.mode = _check_mode(mode)
        self.path = model_path("vosk", model, VOSK_ENV, "an unpacked Vosk model directory")
        if not self.path.is_dir():
            raise ConfigError(f"vosk model {str(self.path)!r} is not a directory", "unpack the model archive first")
        self._model: Any = None

    def transcribe(self, audio: str | Path | audio_io.Clip, vocabulary: Sequence[str] | None = None) -> Purpose:
        try:
            import vosk
        except ImportError as exc:
            raise MissingDependencyError(f"the vosk backend needs the vosk package: {exc}",
                                         "install it with: pip install vosk") from exc
        clip = (audio if isinstance(audio, audio_io.Clip) else audio_io.load(audio)).require_sound()
        if self._model is None:
            vosk.SetLogLevel(-1)
            self._model = vosk.Model(str(self.path))
        if self.mode == "scene":
            rec = vosk.KaldiRecognizer(self._model, audio_io.RATE, json.dumps([*_words(vocabulary), "[unk]"]))
        else:
            rec = vosk.KaldiRecognizer(self._model, audio_io.RATE)
        rec.SetWords(True)
        rec.AcceptWaveform(clip.raw)
        result = json.loads(rec.FinalResult())
        words = [w for w in result.get("result", []) if w.get("word") != "[unk]"]
        text = " ".join(w["word"] for w in words) or result.get("text", "").replace("[unk]", "").strip()
        if not text:
            raise _nothing(clip.source, "vosk")
        confidence = sum(w.get("conf", 1.0) for w in words) / len(words) if words else None
        return Purpose(text=text, source="speech", confidence=None if confidence is None else round(confidence, 3))
