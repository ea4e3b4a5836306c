"""``poel bench speech``: recognition accuracy and speed on the synthesised phrase set.

For each voice and mode the phrase set (:mod:`.phrases`) is spoken by
espeak-ng and transcribed; the report gives corpus word error rate,
sentence accuracy (exact word match), the real-time factor (seconds of
decoding per second of audio, by the wall clock and in CPU time, which a
busy machine does not inflate) and, for every sentence recognised exactly,
whether the ``rule`` interpreter (looked up by name in the registry) picks
the objects the phrase is about. A sentence the recogniser refuses counts
as all its words deleted. Distractors (sentences that are not purposes)
count how often the recogniser refuses, as it should, rather than turning
them into some purpose.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from poel_core.errors import ConfigError, PoelError
from poel_core.registry import get_registry
from poel_core.scene import DEFAULT_SCENE
from poel_core.speech import scene_vocabulary

from . import audio as audio_io
from .grammar import words_of
from .metrics import edit_distance, word_error_rate
from .phrases import Phrase, load_distractors, load_phrases
from .synth import Voice, synthesize

#: The voices of the default report: the reference voice, then espeak's default synthesiser.
VOICES = (Voice(), Voice(name="en-us"))


@dataclass
class Trial:
    """One phrase through one mode."""

    text: str
    heard: str | None
    confidence: float | None
    seconds_audio: float
    seconds_compute: float  # wall clock
    seconds_cpu: float  # this process's CPU time: the same on a busy machine
    exact: bool
    word_errors: int
    objects_right: bool | None = None  # None: not checked (sentence not recognised exactly)
    relevant: list[str] = field(default_factory=list)
    error: str = ""


def parse_voice(spec: str) -> Voice:
    """'en-us+klatt:140' -> Voice(name='en-us+klatt', words_per_minute=140)."""
    name, _, wpm = spec.partition(":")
    try:
        return Voice(name=name, words_per_minute=int(wpm)) if wpm else Voice(name=name)
    except ValueError:
        raise ConfigError(f"voice {spec!r} is not NAME[:WORDS_PER_MINUTE]", "e.g. en-us+klatt:140") from None


def run_mode(mode: str, phrases: Sequence[Phrase], voice: Voice = Voice(), interpreter: str = "rule",
             backend: str = "sphinx", distractors: Sequence[str] = (), **options: Any) -> dict[str, Any]:
    """Transcribe every phrase (and distractor) in ``mode``; returns the summary and per-sentence trials."""
    registry = get_registry()
    stt = registry.create("speech", backend, mode=mode, **options)
    rule = registry.create("interpreter", interpreter)
    objects = list(DEFAULT_SCENE.objects)
    vocabulary = scene_vocabulary(objects)
    clips = [audio_io.load(synthesize(p.text, voice)) for p in phrases]
    try:  # load the model and compile the grammar outside the timing
        stt.transcribe(clips[0], vocabulary=vocabulary)
    except PoelError:
        pass  # a refusal here is measured below like any other
    trials: list[Trial] = []
    for phrase, clip in zip(phrases, clips, strict=True):
        start, start_cpu = time.perf_counter(), time.process_time()
        try:
            heard = stt.transcribe(clip, vocabulary=vocabulary)
            text, confidence, error = heard.text, heard.confidence, ""
        except PoelError as exc:
            text, confidence, error = None, None, exc.message
        elapsed, cpu = time.perf_counter() - start, time.process_time() - start_cpu
        hyp = words_of(text or "")
        trial = Trial(phrase.text, text, confidence, round(clip.seconds, 3), round(elapsed, 4), round(cpu, 4),
                      hyp == phrase.words, edit_distance(phrase.words, hyp), error=error)
        if trial.exact:
            got = rule.interpret(text, objects)
            trial.relevant = list(got.relevant)
            trial.objects_right = got.matched and set(got.relevant) == set(phrase.relevant)
        trials.append(trial)
    exact = [t for t in trials if t.exact]
    audio_seconds = sum(t.seconds_audio for t in trials)
    accepted: list[dict[str, str]] = []
    for text in distractors:
        try:
            accepted.append({"said": text, "heard": stt.transcribe(synthesize(text, voice),
                                                                   vocabulary=vocabulary).text})
        except PoelError:
            pass
    return {
        "voice": voice.key(),
        "mode": mode,
        "backend": backend,
        "sentences": len(trials),
        "sentence_accuracy": round(len(exact) / len(trials), 4),
        "wer": round(word_error_rate([p.words for p in phrases], [words_of(t.heard or "") for t in trials]), 4),
        "refused": sum(1 for t in trials if t.heard is None),
        "objects_right": sum(1 for t in exact if t.objects_right),
        "objects_checked": len(exact),
        "realtime_factor": round(sum(t.seconds_compute for t in trials) / audio_seconds, 4),
        "cpu_realtime_factor": round(sum(t.seconds_cpu for t in trials) / audio_seconds, 4),
        "seconds_audio": round(audio_seconds, 2),
        "distractors": len(distractors),
        "distractors_refused": len(distractors) - len(accepted),
        "distractors_accepted": accepted,
        "trials": [asdict(t) for t in trials],
    }


def run(modes: Sequence[str] = ("scene", "open"), voices: Sequence[Voice] = VOICES, limit: int | None = None,
        **options: Any) -> dict[str, Any]:
    """The whole benchmark: every voice and mode over the phrase set (the first ``limit`` phrases if given)."""
    phrases = load_phrases()[:limit] if limit else load_phrases()
    distractors = load_distractors()[:limit] if limit else load_distractors()
    return {"phrases": len(phrases),
            "runs": [run_mode(m, phrases, voice=v, distractors=distractors, **options) for v in voices for m in modes]}
