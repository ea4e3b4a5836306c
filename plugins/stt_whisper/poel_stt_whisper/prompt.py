"""The decoder's prompt and hotwords, built from the scene the purpose is about.

Whisper tiny.en without context hears a synthetic "learn to manipulate blue
objects" as "... the objects" and "the brown box" as "the round box". Its
``initial_prompt`` is text the decoder treats as what was said just before,
and ``hotwords`` a list of words it should favour, so both carry the
scene: the colours and kinds of its objects (from the vocabulary the core
passes, :func:`poel_core.speech.scene_vocabulary`) and the verbs of the
purpose phrasings and of the 24 evaluation goals (reach, push, pick up,
put). Nothing here names a particular scene; a scene with a yellow ball
gets a prompt about a yellow ball.
"""

from __future__ import annotations

from collections.abc import Sequence

from poel_stt_speech.grammar import STANDALONE, lexicon
from poel_task_tabletop.goals import goal_suite

from poel_core.speech import PURPOSE_ACTIONS, PURPOSE_EXCLUSIONS, PURPOSE_PLACEMENTS

#: The verbs a goal category is reached by: what a user asks for to get those goals learned.
CATEGORY_VERBS = {
    "reaching": ("reach", "touch"),
    "pushing": ("push", "move"),
    "pick_place": ("pick up", "lift", "put"),
    "posture": ("move",),
}


def goal_verbs() -> list[str]:
    """Verbs of the 24 goals' categories, then the purpose phrasings' own, without repeats."""
    verbs = [v for g in goal_suite() for v in CATEGORY_VERBS.get(g.category, ())]
    return list(dict.fromkeys([*verbs, *PURPOSE_ACTIONS, *PURPOSE_PLACEMENTS]))


def _join(words: Sequence[str], last: str = "and") -> str:
    words = list(words)
    return words[0] if len(words) == 1 else f"{', '.join(words[:-1])} {last} {words[-1]}"


def object_phrases(vocabulary: Sequence[str]) -> list[str]:
    """'the red cube', 'the brown box' ...: each colour with its kind.

    :func:`poel_core.speech.scene_vocabulary` names each object ("red
    cube"); a vocabulary of words alone is read by its order, a colour
    belonging to the kind after it or, when another colour or nothing
    follows, to the kind before it. A wrong pairing only costs a less apt
    prompt, never a wrong answer: the words are the same.
    """
    lex = lexicon(vocabulary)
    if lex.pairs:
        return list(dict.fromkeys(f"the {colour} {kind}" for colour, kind in lex.pairs))
    kinds = [w for w in lex.singular if w not in ("object", "thing", "one")]
    words = [w for w in vocabulary if w in lex.colours or w in kinds]
    phrases = []
    for i, word in enumerate(words):
        if word in lex.colours:
            after = next((w for w in words[i + 1:i + 2] if w in kinds), None)
            before = next((w for w in reversed(words[:i]) if w in kinds), None)
            kind = after or before or (kinds[0] if kinds else "object")
            phrases.append(f"the {word} {kind}")
    return list(dict.fromkeys(phrases)) or [f"the {k}" for k in kinds]


def initial_prompt(vocabulary: Sequence[str]) -> str:
    """Sentences naming the scene's objects, the purposes' verbs and their usual noun phrases.

    The noun phrases ("blue objects", "all the cubes", "everything except
    the red one") are the scene grammar's shapes filled with this scene's
    words: without them tiny.en favours "the object" over "blue objects".
    """
    lex = lexicon(vocabulary)
    kinds = [w for w in lex.plural if w not in ("objects", "things", "ones")]
    phrases = [f"{c} objects" for c in lex.colours] + [f"all the {k}" for k in kinds]
    if lex.colours:
        phrases.append(f"everything except the {lex.colours[0]} one")
    return (f"On the table: {_join(object_phrases(vocabulary))}. "
            f"The robot learns to {_join(goal_verbs(), 'or')} them: {', '.join(phrases)}.")


def hotwords(vocabulary: Sequence[str]) -> str:
    """The scene's content words, its verbs and the purposes' quantifiers, for faster-whisper's ``hotwords``.

    "except" and "everything" are there because tiny.en turns "the cubes
    except the green one" into "the cube next step to the green one".
    """
    lex = lexicon(vocabulary)
    quantifiers = [w for phrase in (*PURPOSE_EXCLUSIONS, *STANDALONE, "all") for w in phrase.split()]
    return " ".join(dict.fromkeys([*lex.colours, *lex.singular, *lex.plural, *goal_verbs(), *quantifiers]))
