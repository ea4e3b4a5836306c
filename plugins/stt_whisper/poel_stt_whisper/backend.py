"""The ``whisper`` speech backend: faster-whisper (CTranslate2) on a local model, open vocabulary.

Two modes, as for sphinx:

* ``scene`` (default): the decoder gets the scene's objects, verbs and
  noun phrases as its initial prompt (:mod:`.prompt`), which is what turns
  a synthetic "the round box" back into "the brown box" (hotwords on top,
  option ``hotwords``, measured no better on the benchmark);
* ``open``: no prompt, Whisper as it comes.

Whisper writes down whatever was said, so every transcript goes through
the purpose-or-not check (:mod:`poel_stt_speech.purpose_check`): small
talk, questions and the words Whisper invents for noise ("Thank you.")
are refused with the reason, as sphinx's grammar refuses them by not
matching. Silence is refused before decoding (:meth:`Clip.require_sound`).

Decoding uses a beam of 5 on one CPU thread (``cpu_threads=1``) with no
temperature fallback. On a purpose-length clip the encoder (which always
sees a padded 30 s window) dominates, so the beam costs little over
greedy decoding; ``poel bench speech`` measures accuracy and the
real-time factor for these settings.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from poel_stt_speech import audio as audio_io
from poel_stt_speech.grammar import words_of
from poel_stt_speech.purpose_check import check
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import ConfigError, PoelError
from poel_core.records import Purpose
from poel_core.speech import scene_vocabulary

from . import model as model_files
from .plugin import COMPUTE_TYPES, MODES
from .prompt import hotwords, initial_prompt


class WhisperSpeech:
    """Audio -> :class:`Purpose` with Whisper; options are the factory's keyword arguments.

    ``model``: a CTranslate2 model folder or a locally cached size (default:
    the bundled tiny.en); ``mode``: scene or open; ``cpu_threads`` (1);
    ``beam_size`` (5); ``compute_type`` (int8); ``check`` (True: refuse
    transcripts that are not purposes); ``hotwords`` (False: also pass the
    scene's words as hotwords in scene mode).
    """

    name = "whisper"

    def __init__(self, model: str | None = None, mode: str = "scene", cpu_threads: int = 1, beam_size: int = 5,
                 compute_type: str = "int8", check: bool = True, hotwords: bool = False,
                 language: str = "en") -> None:
        if mode not in MODES:
            raise ConfigError(f"unknown speech mode {mode!r}", f"choose one of: {', '.join(MODES)}")
        if compute_type not in COMPUTE_TYPES:
            raise ConfigError(f"unknown compute_type {compute_type!r}", f"choose one of: {', '.join(COMPUTE_TYPES)}")
        for label, value, low in (("cpu_threads", cpu_threads, 0), ("beam_size", beam_size, 1)):
            if not isinstance(value, int) or isinstance(value, bool) or value < low:
                raise ConfigError(f"whisper {label}={value!r} is not an integer >= {low}", f"e.g. {label}=1")
        self.mode, self.language = mode, language
        self.cpu_threads, self.beam_size, self.compute_type = cpu_threads, beam_size, compute_type
        self.check, self.use_hotwords = bool(check), bool(hotwords)
        self.path = model_files.resolve(model)  # fails now, with the folder's name, not at the first clip
        self._model: Any = None

    @property
    def model(self) -> Any:
        """The loaded faster-whisper model (loaded on first use, shared within the process)."""
        if self._model is None:
            self._model = model_files.load(self.path, self.cpu_threads, self.compute_type)
        return self._model

    def decode(self, clip: audio_io.Clip, vocabulary: Sequence[str]) -> tuple[str, float | None]:
        """Whisper's transcript of a clip and its mean token probability (None when it wrote nothing)."""
        import numpy as np

        samples = clip.samples.astype(np.float32) / 32768.0  # (N,) in [-1, 1] at 16 kHz, Whisper's input
        context: dict[str, Any] = {}
        if self.mode == "scene":
            context["initial_prompt"] = initial_prompt(vocabulary)
            if self.use_hotwords:
                context["hotwords"] = hotwords(vocabulary)
        segments, _ = self.model.transcribe(
            samples, language=self.language, beam_size=self.beam_size, temperature=0.0,
            condition_on_previous_text=False, without_timestamps=True, vad_filter=False, **context)
        parts = [(s.text, s.avg_logprob) for s in segments]
        text = " ".join(t.strip() for t, _ in parts).strip()
        if not parts:
            return text, None
        return text, math.exp(sum(lp for _, lp in parts) / len(parts))  # geometric mean token probability

    def transcribe(self, audio: str | Path | audio_io.Clip, vocabulary: Sequence[str] | None = None) -> Purpose:
        """Recognise a spoken purpose; refuse silence, and (with ``check``) whatever is not a purpose."""
        clip = (audio if isinstance(audio, audio_io.Clip) else audio_io.load(audio)).require_sound()
        vocab = list(vocabulary) if vocabulary else scene_vocabulary(DEFAULT_SCENE.objects)
        text, confidence = self.decode(clip, vocab)
        if self.check:
            verdict = check(text, vocab)
            if not verdict.purpose:
                heard = f"heard {text!r}: " if text else ""
                raise PoelError(f"no purpose in {clip.source} (whisper {heard}{verdict.reason})",
                                "say what the robot should learn, e.g. 'pick up the red cube'")
        words = " ".join(words_of(text))
        if not words:
            raise PoelError(f"no purpose recognised in {clip.source} (whisper heard nothing)",
                            "speak a purpose such as 'pick up the red cube'")
        return Purpose(text=words, source="speech",
                       confidence=None if confidence is None else round(confidence, 3))
