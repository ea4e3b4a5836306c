"""Scene vocabulary -> a JSGF grammar of purpose sentences.

Sphinx's general language model hears a synthetic voice's purposes as
noise ("pick up the red cube" -> "to the reds to"; no sentence of the
phrase set right, see ``poel bench speech``). A small
grammar that only admits purpose sentences about the objects in the scene
turns the same audio into the right words, so ``scene`` mode decodes
against this grammar. It is built from the flat vocabulary the core passes
(:func:`poel_core.speech.scene_vocabulary`) and the core's purpose
phrasings. Words are sorted into colours and singular/plural nouns, and
the grammar keeps English number agreement ("the red cube", "blue
objects", "the red and green cubes", never "blue object"): every rule that
keeps a wrong sentence out also keeps the decoder from drifting into it.

Sentence shapes (square brackets optional)::

    [lead] action objects [exclusion]                 pick up the red cube
    [lead] placement objects [place] [exclusion]      put the green cube in the grey box
    objects [lead] action pronoun [place]             the blue cube, pick it up
    place [lead] placement objects                    into the brown box, put the red cube
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

from poel_core.speech import (
    PURPOSE_ACTIONS,
    PURPOSE_EXCLUSIONS,
    PURPOSE_PLACEMENTS,
    PURPOSE_PLACES,
    PURPOSE_PRONOUNS,
    PURPOSE_VERBS,
)

#: Colour words a scene may use; any other content word of the vocabulary is a noun.
COLOURS = frozenset(
    "red green blue yellow orange purple violet pink black white grey gray brown "
    "cyan magenta teal navy silver gold golden beige maroon olive".split()
)
#: Nouns every purpose may use, whatever the scene: (singular, plural).
GENERIC_NOUNS = (("object", "objects"), ("thing", "things"), ("one", "ones"))
#: Whole noun phrases that need no noun ("learn to grasp everything").
STANDALONE = ("everything", "anything")
#: Determiners by number; "every" and "both" are left out: "every thing" and "both" are heard
#: in "everything" and in "push", and purposes rarely need them.
SINGULAR_DETERMINERS = ("the", "a")
PLURAL_DETERMINERS = ("the", "all", "all the", "all of the")
LEADS = tuple(v for v in PURPOSE_VERBS if v)
#: Vocabulary words the grammar places itself; never treated as nouns.
FUNCTION_WORDS = frozenset(
    {w for phrase in (*SINGULAR_DETERMINERS, *PLURAL_DETERMINERS, *STANDALONE, *PURPOSE_EXCLUSIONS,
                      *PURPOSE_PLACES, *PURPOSE_PRONOUNS) for w in phrase.split()}
    | {"and", "or", "of", "all", "every", "both", "except", "not"}
)


@dataclass(frozen=True)
class Lexicon:
    """Content words of a scene's purposes, by role."""

    colours: tuple[str, ...]
    singular: tuple[str, ...]
    plural: tuple[str, ...]

    @property
    def words(self) -> tuple[str, ...]:
        return self.colours + self.singular + self.plural


def words_of(text: str) -> list[str]:
    """Lower-case words of a phrase ("Blue-cube!" -> ["blue", "cube"])."""
    return re.findall(r"[a-z]+(?:'[a-z]+)?", text.lower().replace("_", " "))


def _plurals(word: str) -> tuple[str, ...]:
    return (word + "es", word + "s") if word.endswith(("s", "x", "z", "ch", "sh")) else (word + "s",)


def lexicon(vocabulary: Iterable[str], known: Callable[[str], bool] = lambda w: True) -> Lexicon:
    """Sort vocabulary words into colours and nouns; drop words ``known`` rejects (not in the dictionary).

    A noun is plural when the vocabulary also holds its singular ("boxes"
    beside "box"); a singular gets its regular plural when ``known``
    accepts that word, so a scene that lists only "cube" still hears "cubes".
    """
    words: list[str] = []
    for phrase in vocabulary:
        words += [w for w in words_of(phrase) if w not in FUNCTION_WORDS and w not in words and known(w)]
    colours = [w for w in words if w in COLOURS]
    nouns = [s for s, _ in GENERIC_NOUNS] + [p for _, p in GENERIC_NOUNS] + [w for w in words if w not in COLOURS]
    plural_of = {p: w for w in nouns for p in _plurals(w)}
    singular = list(dict.fromkeys(w for w in nouns if w not in plural_of))
    plural = list(dict.fromkeys(w for w in nouns if w in plural_of))
    for w in singular:
        if not any(form in plural for form in _plurals(w)):
            plural += [form for form in _plurals(w) if known(form)][:1]
    return Lexicon(tuple(colours), tuple(singular), tuple(plural))


def _alt(phrases: Sequence[str]) -> str:
    """JSGF alternatives, longest first; an empty list is JSGF's <VOID> (matches nothing)."""
    items = sorted({p for p in phrases if p}, key=lambda p: (-len(p), p))
    return " | ".join(items) if items else "<VOID>"


def _with_pronoun(verb: str) -> str:
    """'pick up' -> 'pick (it | them) up'; 'lift' -> 'lift (it | them)'."""
    pronouns = f"({_alt(PURPOSE_PRONOUNS)})"
    head, _, particle = verb.partition(" ")
    if particle == "up":  # a phrasal verb splits around its object
        return f"{head} {pronouns} up"
    return f"{verb} {pronouns}"


def rules(lex: Lexicon, name: str = "purpose") -> dict[str, str]:
    """The grammar as JSGF rule expansions, public rule ``name`` first."""
    if not lex.singular:
        raise ValueError("a purpose grammar needs at least one noun")
    lead = "[<lead>] " if LEADS else ""
    return {
        name: "<command> | <fronted> | <placefirst>",
        "command": f"{lead}(<action> <objects> | <placement> <objects> [<place>]) [<exclusion>]",
        "fronted": f"<objects> {lead}<act_on_pronoun> [<place>]",
        "placefirst": f"<place> {lead}<placement> <objects>",
        "objects": "<np> (and <np>)*",
        "np": "<singular_np> | <plural_np> | <standalone>",
        "singular_np": "<singular_det> [<colour>] <singular>",
        "plural_np": "[<plural_det>] [<colour> (and <colour>)*] <plural>",
        "place": "<preposition> <np>",
        "exclusion": "<except> (<np> | <colour>)",
        "lead": _alt(LEADS),
        "action": _alt(PURPOSE_ACTIONS),
        "placement": _alt(PURPOSE_PLACEMENTS),
        "preposition": _alt(PURPOSE_PLACES),
        "except": _alt(PURPOSE_EXCLUSIONS),
        "act_on_pronoun": _alt([_with_pronoun(v) for v in (*PURPOSE_ACTIONS, *PURPOSE_PLACEMENTS)]),
        "singular_det": _alt(SINGULAR_DETERMINERS),
        "plural_det": _alt(PLURAL_DETERMINERS),
        "standalone": _alt(STANDALONE),
        "colour": _alt(lex.colours),
        "singular": _alt(lex.singular),
        "plural": _alt(lex.plural),
    }


def jsgf(lex: Lexicon, name: str = "purpose") -> str:
    """The grammar as JSGF text (public rule ``<name>``), for inspection and for other engines.

    The sphinx backend decodes the same rules compiled to a word automaton
    (:mod:`.automaton`); a test checks that pocketsphinx's own JSGF
    compiler accepts the same sentences.
    """
    table = rules(lex, name)
    lines = ["#JSGF V1.0;", f"grammar {name};"]
    lines += [f"{'public ' if rule == name else ''}<{rule}> = {body};" for rule, body in table.items()]
    return "\n".join(lines) + "\n"


def grammar_words(lex: Lexicon) -> set[str]:
    """Every word the grammar can produce (each must have a pronunciation)."""
    phrases = (*LEADS, *PURPOSE_ACTIONS, *PURPOSE_PLACEMENTS, *PURPOSE_PLACES, *PURPOSE_EXCLUSIONS,
               *PURPOSE_PRONOUNS, *SINGULAR_DETERMINERS, *PLURAL_DETERMINERS, *STANDALONE, *lex.words, "and", "up")
    return {w for p in phrases for w in words_of(p)}
