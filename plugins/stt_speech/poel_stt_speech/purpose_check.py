"""Purpose or not: is a transcript something the robot should learn, or small talk, a question, noise?

A grammar-bound recogniser (sphinx in scene mode) can only return purpose
sentences, so it refuses by failing to match. An open-vocabulary one
(Whisper) writes down whatever was said, "what time is it?" as faithfully
as "pick up the red cube", so its transcript must be checked before it
becomes a purpose. A transcript is a purpose when it

1. is not a question: no ``?`` and no question word or inverted auxiliary
   in front ("what ...", "is it ..."), except a polite request
   ("can you pick up the red cube?"), which is an instruction;
2. names a task: a verb of the scene's purposes (:mod:`poel_core.speech`)
   or of manipulation in general, in any inflection ("grabbing", "pushed");
3. names something in the scene: a word of the scene vocabulary (colour,
   object kind, "everything") or a generic object noun ("block", "item").

The rules are deliberately plain: ``poel bench speech`` measures how many
distractors (small talk, questions, noise) they refuse and how many
purposes they keep, and the check's reason is what the user reads.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from poel_core.speech import PURPOSE_ACTIONS, PURPOSE_PLACEMENTS, PURPOSE_VERBS

from .grammar import STANDALONE, lexicon, words_of

#: Task verbs beyond the scene grammar's, as people say a purpose in their own words.
GENERAL_VERBS = (
    "grab", "hold", "carry", "take", "place", "drop", "shove", "slide", "nudge", "raise", "handle", "explore",
    "practise", "practice", "train", "play", "stack", "sort", "arrange", "collect", "gather", "pile", "poke",
    "tap", "squeeze", "pinch", "tip", "flip", "rotate", "shift", "drag", "pull", "transport",
    "study", "master", "focus", "work", "interact", "pack", "load", "fill", "empty", "deliver",
)
#: Object nouns that fit any scene ("the green block"): a kind word may be said in other words.
GENERIC_OBJECTS = (
    "block", "brick", "cuboid", "container", "bin", "crate", "basket", "tray", "item", "toy", "stuff", "piece",
    "thing", "object", "one",
)
QUESTION_WORDS = frozenset("what where when why who whom whose which how".split())
AUXILIARIES = frozenset("is are was were do does did can could would will shall should may might have has am".split())
#: "can you ...", "could you please ...": a request phrased as a question.
REQUEST_OPENERS = ("can you", "could you", "would you", "will you", "can the robot", "could the robot")


@dataclass(frozen=True)
class Verdict:
    """Whether a transcript is a purpose; ``reason`` says why not (empty when it is)."""

    purpose: bool
    reason: str = ""


def _forms(verb: str) -> set[str]:
    """Inflections of a verb's head word: 'drop' -> drop, drops, dropped, dropping; 'shove' -> shoving ..."""
    v = verb.split()[0]
    forms = {v, v + "s", v + "es", v + "ed", v + "d", v + "ing", v + v[-1] + "ing", v + v[-1] + "ed"}
    if v.endswith("e"):
        forms.add(v[:-1] + "ing")
    return forms


def task_words() -> frozenset[str]:
    """Every accepted inflection of every task verb."""
    verbs = [v for v in (*PURPOSE_VERBS, *PURPOSE_ACTIONS, *PURPOSE_PLACEMENTS, *GENERAL_VERBS) if v]
    return frozenset(f for v in verbs for f in _forms(v))


def object_words(vocabulary: Iterable[str]) -> frozenset[str]:
    """Words that point at something in the scene: its colours and kinds, generic nouns, 'everything'."""
    lex = lexicon(vocabulary)
    generic = {f for w in GENERIC_OBJECTS for f in (w, w + "s", w + "es")}
    return frozenset({*lex.words, *STANDALONE, "all", *generic})


def _strip_request(words: list[str]) -> list[str] | None:
    """The instruction inside a polite request ('can you please lift it' -> 'lift it'), else None."""
    text = " ".join(words)
    for opener in REQUEST_OPENERS:
        if text.startswith(opener + " "):
            rest = words[len(opener.split()):]
            return rest[1:] if rest[:1] == ["please"] else rest
    return None


def check(text: str, vocabulary: Sequence[str]) -> Verdict:
    """Judge one transcript against the scene's vocabulary (see the module docstring for the rules)."""
    words = words_of(text)
    if not words:
        return Verdict(False, "nothing was said")
    request = _strip_request(words)
    tasks = task_words()
    if request is not None and request and request[0] in tasks:
        words = request
    elif text.rstrip().endswith("?") or words[0] in QUESTION_WORDS or (
            words[0] in AUXILIARIES and len(words) > 1 and words[1] in {"i", "you", "it", "we", "they", "there",
                                                                        "he", "she", "this", "that", "the"}):
        return Verdict(False, "it is a question, not a purpose")
    if not any(w in tasks for w in words):
        return Verdict(False, "it names no task for the robot (no verb such as pick up, push, reach, lift, put)")
    if not any(w in object_words(vocabulary) for w in words):
        return Verdict(False, "it names nothing in the scene (no colour, object or 'everything')")
    return Verdict(True)
