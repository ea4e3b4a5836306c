"""The ``whisper`` speech backend: faster-whisper (CTranslate2) on a local model, open vocabulary.

Two modes, as for sphinx:

* ``scene`` (default): the decoder gets the scene's objects, verbs and
  noun phrases as its initial prompt (:mod:`.prompt`), which is what turns
  a synthetic "the round box" back into "the brown box" (hotwords on top,
  option ``hotwords``, measured no better on the benchmark); then, of the
  beam's hypotheses and sphinx's reading against the scene grammar, a
  grammar sentence wins over Whisper's best guess when Whisper finds it
  nearly as likely (:mod:`.grammar_choice`; option ``grammar``, with
  ``second_opinion`` and ``margin``);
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
from functools import lru_cache
from pathlib import Path
from typing import Any

from poel_stt_speech import audio as audio_io
from poel_stt_speech.automaton import WordDFA
from poel_stt_speech.grammar import lexicon, rules, words_of
from poel_stt_speech.purpose_check import check
from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import ConfigError, PoelError
from poel_core.records import Purpose
from poel_core.speech import scene_vocabulary

from . import model as model_files
from .decoding import Decoding
from .grammar_choice import MARGIN, Choice, choose
from .plugin import COMPUTE_TYPES, MODES, SECOND_OPINIONS
from .prompt import hotwords, initial_prompt


@lru_cache(maxsize=8)
def scene_grammar(vocabulary: tuple[str, ...]) -> WordDFA:
    """The scene grammar's word automaton (as sphinx decodes with), compiled once per vocabulary."""
    return WordDFA.compile(rules(lexicon(vocabulary)), "purpose")


class WhisperSpeech:
    """Audio -> :class:`Purpose` with Whisper; options are the factory's keyword arguments.

    ``model``: a CTranslate2 model folder or a locally cached size (default:
    the bundled tiny.en); ``mode``: scene or open; ``cpu_threads`` (1);
    ``beam_size`` (5); ``compute_type`` (int8); ``check`` (True: refuse
    transcripts that are not purposes); ``hotwords`` (False: also pass the
    scene's words as hotwords in scene mode); ``grammar`` (True: in scene
    mode prefer a scene-grammar sentence Whisper finds within ``margin``
    nats per token of its best guess, from its N best or from
    ``second_opinion``, "sphinx" or "none"). ``last_choice`` records how
    the last scene-mode sentence was chosen.
    """

    name = "whisper"

    def __init__(self, model: str | None = None, mode: str = "scene", cpu_threads: int = 1, beam_size: int = 5,
                 compute_type: str = "int8", check: bool = True, hotwords: bool = False,
                 language: str = "en", grammar: bool = True, second_opinion: str = "sphinx",
                 margin: float = MARGIN) -> None:
        if mode not in MODES:
            raise ConfigError(f"unknown speech mode {mode!r}", f"choose one of: {', '.join(MODES)}")
        if compute_type not in COMPUTE_TYPES:
            raise ConfigError(f"unknown compute_type {compute_type!r}", f"choose one of: {', '.join(COMPUTE_TYPES)}")
        for label, value, low in (("cpu_threads", cpu_threads, 0), ("beam_size", beam_size, 1)):
            if not isinstance(value, int) or isinstance(value, bool) or value < low:
                raise ConfigError(f"whisper {label}={value!r} is not an integer >= {low}", f"e.g. {label}=1")
        self.mode, self.language = mode, language
        self.cpu_threads, self.beam_size, self.compute_type = cpu_threads, beam_size, compute_type
        if second_opinion not in SECOND_OPINIONS:
            raise ConfigError(f"unknown second_opinion {second_opinion!r}",
                              f"choose one of: {', '.join(SECOND_OPINIONS)}")
        if not isinstance(margin, int | float) or isinstance(margin, bool) or margin < 0:
            raise ConfigError(f"whisper margin={margin!r} is not a number >= 0", "e.g. margin=2.0")
        self.check, self.use_hotwords = bool(check), bool(hotwords)
        self.grammar, self.second_opinion, self.margin = bool(grammar), second_opinion, float(margin)
        self.path = model_files.resolve(model)  # fails now, with the folder's name, not at the first clip
        self._model: Any = None
        self._sphinx: Any = None
        self.last_choice: Choice | None = None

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
        if self.mode == "scene" and self.grammar and Decoding.fits(samples):
            return self._decode_scene(clip, samples, vocabulary)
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

    def _decode_scene(self, clip: audio_io.Clip, samples: Any, vocabulary: Sequence[str]) -> tuple[str, float | None]:
        """Whisper's N best, then the grammar's choice among them and sphinx's sentence (:mod:`.grammar_choice`)."""
        decoding = Decoding(self.model, samples, initial_prompt(vocabulary),
                            hotwords(vocabulary) if self.use_hotwords else None, self.language)
        choice = choose(decoding.nbest(self.beam_size), scene_grammar(tuple(vocabulary)).accepts,
                        lambda: self._sphinx_sentence(clip, vocabulary), decoding.score, self.margin)
        self.last_choice = choice
        return ("", None) if choice is None else (choice.text, math.exp(choice.logprob))

    def _sphinx_sentence(self, clip: audio_io.Clip, vocabulary: Sequence[str]) -> list[str] | None:
        """Sphinx's scene-grammar sentence for the clip, or None (no sentence, or sphinx unavailable)."""
        if self.second_opinion == "none" or self._sphinx is False:
            return None
        try:
            if self._sphinx is None:
                from poel_stt_speech.sphinx import SphinxSpeech

                self._sphinx = SphinxSpeech(mode="scene")
            return words_of(self._sphinx.transcribe(clip, vocabulary=vocabulary).text)
        except PoelError as exc:
            if self._sphinx is None:  # pocketsphinx missing or its model broken: go on without it
                self._sphinx = False
                import warnings

                warnings.warn(f"whisper: no sphinx second opinion ({exc.message})", stacklevel=2)
            return None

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
