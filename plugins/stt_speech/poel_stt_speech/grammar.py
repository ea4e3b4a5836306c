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
objects", "the red and green cubes", never "blue object") and, where the
vocabulary names the scene's objects ("grey box"), each kind to its own
colours (never "the red box" without a red box): every rule that keeps a
wrong sentence out also keeps the decoder from drifting into it.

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
GENERIC_SINGULAR = frozenset(s for s, _ in GENERIC_NOUNS)  # "a red object" fits any scene with a red thing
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
    #: (colour, singular noun) of each object the vocabulary names ("red cube"); a noun named here takes only
    #: its own colours, other nouns ("object", or every noun of a words-only vocabulary) take any colour.
    pairs: tuple[tuple[str, str], ...] = ()

    @property
    def words(self) -> tuple[str, ...]:
        return self.colours + self.singular + self.plural

    def colours_of(self, noun: str) -> tuple[str, ...]:
        """The colours a singular noun may take: its objects' colours when the vocabulary names any, else all."""
        own = tuple(c for c, n in self.pairs if n == noun and noun not in GENERIC_SINGULAR)
        return own or self.colours

    def plural_of(self, noun: str) -> str | None:
        """A singular noun's plural in this lexicon ("box" -> "boxes"), or None."""
        return next((p for p in _plurals(noun) if p in self.plural), None)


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
    names = [words_of(phrase) for phrase in vocabulary]
    pairs = [(n[0], n[1]) for n in names if len(n) == 2 and n[0] in colours and n[1] in singular]
    return Lexicon(tuple(colours), tuple(singular), tuple(plural), tuple(dict.fromkeys(pairs)))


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
        "singular_np": "<singular_det> <singular_nominal>",
        "plural_np": "[<plural_det>] <plural_nominal>",
        **_nominals(lex),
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
    }


def _nominals(lex: Lexicon) -> dict[str, str]:
    """Colour + noun rules that keep each noun to its own colours ("red cube", never "red box" without one).

    Nouns that take the same colours share one rule pair: ``<colour_k>`` the
    colours, ``[<colour_k>] (nouns)`` singular, ``[<colour_k> (and
    <colour_k>)*] (plurals)`` plural, so "the red and green cubes" stays a
    sentence and "the red and grey cubes" does not.
    """
    groups: dict[tuple[str, ...], list[str]] = {}
    for noun in lex.singular:
        groups.setdefault(lex.colours_of(noun), []).append(noun)
    table: dict[str, str] = {}
    singular, plural = [], []
    for k, (colours, nouns) in enumerate(groups.items()):
        table[f"colour_{k}"] = _alt(colours)
        singular.append(f"[<colour_{k}>] ({_alt(nouns)})")
        plurals = [p for p in map(lex.plural_of, nouns) if p]
        if plurals:
            plural.append(f"[<colour_{k}> (and <colour_{k}>)*] ({_alt(plurals)})")
    # plurals no singular owns ("scissors" in a vocabulary) take any colour
    orphans = [p for p in lex.plural if p not in {lex.plural_of(n) for n in lex.singular}]
    if orphans:
        plural.append(f"[<colour> (and <colour>)*] ({_alt(orphans)})")
    table["singular_nominal"] = " | ".join(singular)
    table["plural_nominal"] = " | ".join(plural) or "<VOID>"
    return table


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
