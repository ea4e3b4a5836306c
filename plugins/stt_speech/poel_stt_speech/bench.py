"""``poel bench speech``: every speech backend and mode on synthesised purposes, distractors and noise.

For each backend (every one registered that can be built here; one that
cannot, such as vosk without a model, is listed with the reason), mode and
voice, the phrase set (:mod:`.phrases`: purposes of the scene grammar and
purposes in free words) is spoken by espeak-ng and transcribed. The report
gives, per phrase group:

* sentence accuracy (exact word match) and corpus word error rate (a
  refused sentence counts as all its words deleted);
* object accuracy: whether the ``rule`` interpreter (looked up by name in
  the registry), given what was heard, picks exactly the objects the
  purpose is about; a refusal counts as wrong. This is what matters
  downstream: "pick up the rad cube" is a word error but the right cube;
* distractors refused: sentences that are not purposes (small talk,
  questions) and sounds that are not speech (noise, hum, silence) should be
  refused, not turned into some purpose;
* the real-time factor: seconds of decoding per second of audio, by the
  wall clock and in CPU time (which a busy machine does not inflate).

``summary`` aggregates the voices per backend and mode; ``best`` is the
backend and mode with the highest mean of the two object accuracies and
the distractor refusal rate, which is how the default backend is chosen.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from poel_task_tabletop.scene import DEFAULT_SCENE

from poel_core.errors import ConfigError, PoelError
from poel_core.registry import get_registry
from poel_core.speech import scene_vocabulary

from . import audio as audio_io
from .grammar import words_of
from .metrics import edit_distance, word_error_rate
from .phrases import Phrase, load_distractors, load_free_phrases, load_phrases
from .synth import NOISES, Voice, noise, synthesize

#: The voices of the default report: the reference voice (Klatt), espeak's default synthesiser, a British
#: female variant.
VOICES = (Voice(), Voice(name="en-us"), Voice(name="en-gb+f3"))
MODES = ("scene", "open")
GROUPS = ("grammar", "free")


@dataclass
class Trial:
    """One phrase through one backend and mode."""

    text: str
    free: bool
    heard: str | None
    confidence: float | None
    seconds_audio: float
    seconds_compute: float  # wall clock
    seconds_cpu: float  # this process's CPU time: the same on a busy machine
    exact: bool
    word_errors: int
    objects_right: bool = False
    relevant: list[str] = field(default_factory=list)
    error: str = ""


def parse_voice(spec: str) -> Voice:
    """'en-us+klatt:140' -> Voice(name='en-us+klatt', words_per_minute=140)."""
    name, _, wpm = spec.partition(":")
    try:
        return Voice(name=name, words_per_minute=int(wpm)) if wpm else Voice(name=name)
    except ValueError:
        raise ConfigError(f"voice {spec!r} is not NAME[:WORDS_PER_MINUTE]", "e.g. en-us+klatt:140") from None


def _heard(stt: Any, clip: audio_io.Clip | str, vocabulary: list[str]) -> tuple[str | None, float | None, str]:
    try:
        got = stt.transcribe(clip, vocabulary=vocabulary)
        return got.text, got.confidence, ""
    except PoelError as exc:
        return None, None, exc.message


def _group(trials: Sequence[Trial], phrases: Sequence[Phrase]) -> dict[str, Any]:
    if not trials:
        return {"sentences": 0}
    return {
        "sentences": len(trials),
        "sentence_accuracy": round(sum(t.exact for t in trials) / len(trials), 4),
        "wer": round(word_error_rate([p.words for p in phrases], [words_of(t.heard or "") for t in trials]), 4),
        "object_accuracy": round(sum(t.objects_right for t in trials) / len(trials), 4),
        "objects_right": sum(t.objects_right for t in trials),
        "refused": sum(t.heard is None for t in trials),
    }


def run_mode(mode: str, phrases: Sequence[Phrase], voice: Voice = Voice(), interpreter: str = "rule",
             backend: str = "sphinx", distractors: Sequence[str] = (), noises: Sequence[str] = tuple(NOISES),
             stt: Any = None, **options: Any) -> dict[str, Any]:
    """Transcribe every phrase, distractor and noise with one backend in ``mode``; summary and trials."""
    registry = get_registry()
    stt = stt or registry.create("speech", backend, mode=mode, **options)
    rule = registry.create("interpreter", interpreter)
    objects = list(DEFAULT_SCENE.objects)
    vocabulary = scene_vocabulary(objects)
    clips = [audio_io.load(synthesize(p.text, voice)) for p in phrases]
    _heard(stt, clips[0], vocabulary)  # load the model and compile the grammar outside the timing
    trials: list[Trial] = []
    for phrase, clip in zip(phrases, clips, strict=True):
        start, start_cpu = time.perf_counter(), time.process_time()
        text, confidence, error = _heard(stt, clip, vocabulary)
        elapsed, cpu = time.perf_counter() - start, time.process_time() - start_cpu
        hyp = words_of(text or "")
        trial = Trial(phrase.text, phrase.free, text, confidence, round(clip.seconds, 3), round(elapsed, 4),
                      round(cpu, 4), hyp == phrase.words, edit_distance(phrase.words, hyp), error=error)
        if text:
            got = rule.interpret(text, objects)
            trial.relevant = list(got.relevant)
            trial.objects_right = got.matched and set(got.relevant) == set(phrase.relevant)
        trials.append(trial)
    accepted: list[dict[str, str]] = []
    for label, make in [*((t, lambda t=t: synthesize(t, voice)) for t in distractors),
                        *((f"<{n}>", lambda n=n: noise(n)) for n in noises)]:
        text, _, _ = _heard(stt, _load_or_error(make), vocabulary)
        if text is not None:
            accepted.append({"said": label, "heard": text})
    audio_seconds = sum(t.seconds_audio for t in trials)
    refused = len(distractors) + len(noises) - len(accepted)
    return {
        "backend": backend,
        "mode": mode,
        "voice": voice.key(),
        **{group: _group([t for t in trials if t.free == (group == "free")],
                         [p for p in phrases if p.free == (group == "free")]) for group in GROUPS},
        "sentences": len(trials),
        "sentence_accuracy": round(sum(t.exact for t in trials) / len(trials), 4),
        "object_accuracy": round(sum(t.objects_right for t in trials) / len(trials), 4),
        "realtime_factor": round(sum(t.seconds_compute for t in trials) / audio_seconds, 4),
        "cpu_realtime_factor": round(sum(t.seconds_cpu for t in trials) / audio_seconds, 4),
        "seconds_audio": round(audio_seconds, 2),
        "distractors": len(distractors) + len(noises),
        "distractors_refused": refused,
        "distractors_accepted": accepted,
        "trials": [asdict(t) for t in trials],
    }


def _load_or_error(make: Callable[[], Any]) -> audio_io.Clip | str:
    """A clip, or the path itself when loading refuses it (the backend then refuses it the same way)."""
    path = make()
    try:
        return audio_io.load(path)
    except PoelError:
        return str(path)


def _summary(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per backend and mode: the voices' trials pooled."""
    rows = []
    for key in dict.fromkeys((r["backend"], r["mode"]) for r in runs):
        mine = [r for r in runs if (r["backend"], r["mode"]) == key]
        row: dict[str, Any] = {"backend": key[0], "mode": key[1], "voices": len(mine)}
        for group in GROUPS:
            n = sum(r[group]["sentences"] for r in mine)
            if n:
                row[group] = {
                    "sentences": n,
                    "sentence_accuracy": round(sum(r[group]["sentence_accuracy"] * r[group]["sentences"]
                                                   for r in mine) / n, 4),
                    "wer": round(sum(r[group]["wer"] for r in mine) / len(mine), 4),  # mean over voices
                    "object_accuracy": round(sum(r[group]["objects_right"] for r in mine) / n, 4),
                }
        d = sum(r["distractors"] for r in mine)
        row["distractors_refused"] = round(sum(r["distractors_refused"] for r in mine) / d, 4) if d else None
        seconds = sum(r["seconds_audio"] for r in mine)
        row["realtime_factor"] = round(sum(r["realtime_factor"] * r["seconds_audio"] for r in mine) / seconds, 4)
        row["cpu_realtime_factor"] = round(sum(r["cpu_realtime_factor"] * r["seconds_audio"] for r in mine)
                                           / seconds, 4)
        rows.append(row)
    return rows


def _score(row: dict[str, Any]) -> float:
    parts = [row[g]["object_accuracy"] for g in GROUPS if g in row]
    if row["distractors_refused"] is not None:
        parts.append(row["distractors_refused"])
    return sum(parts) / len(parts)


def buildable(names: Sequence[str], backend_options: dict[str, dict[str, Any]] | None = None
              ) -> tuple[list[str], dict[str, str]]:
    """The backends that can be built here, and for the others the reason they cannot."""
    registry = get_registry()
    ok, skipped = [], {}
    for name in names:
        try:
            registry.create("speech", name, **(backend_options or {}).get(name, {}))
            ok.append(name)
        except PoelError as exc:
            skipped[name] = exc.message
    return ok, skipped


def run(modes: Sequence[str] = MODES, voices: Sequence[Voice] = VOICES, limit: int | None = None,
        backends: Sequence[str] | None = None, backend_options: dict[str, dict[str, Any]] | None = None,
        interpreter: str = "rule", progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """The whole benchmark (the first ``limit`` phrases of each group, and distractors, if given).

    ``backends`` defaults to every registered speech backend; ``backend_options`` maps a backend's name
    to the options it is built with (``{"whisper": {"model": PATH}}``).
    """
    grammar, free = load_phrases(), load_free_phrases()
    distractors = load_distractors()
    if limit:
        grammar, free, distractors = grammar[:limit], free[:limit], distractors[:limit]
    phrases = grammar + free
    names = list(backends) if backends else get_registry().names("speech")
    ok, skipped = buildable(names, backend_options)
    runs = []
    for backend in ok:
        for mode in modes:
            stt = get_registry().create("speech", backend, mode=mode, **(backend_options or {}).get(backend, {}))
            for voice in voices:
                if progress:
                    progress(f"{backend} / {mode} / {voice.key()}")
                runs.append(run_mode(mode, phrases, voice=voice, backend=backend, distractors=distractors,
                                     stt=stt, interpreter=interpreter))
    summary = _summary(runs)
    best = max(summary, key=_score) if summary else None
    return {"phrases": len(phrases), "grammar_phrases": len(grammar), "free_phrases": len(free),
            "voices": [v.key() for v in voices], "skipped": skipped, "summary": summary,
            "best": None if best is None else {"backend": best["backend"], "mode": best["mode"],
                                               "score": round(_score(best), 4)},
            "runs": runs}
