"""Keyword rules that map a purpose sentence to the objects it is about.

The sentence is split into inclusion and exclusion clauses; in each clause,
colour words bind to the next kind word ("red and green cubes" -> red cube,
green cube), a colour with no kind means any kind ("blue objects"), and a
kind with no colour means every object of that kind. The answer is the
included objects minus the excluded ones. Nothing matched gives
``matched=False`` with a rationale that says what was looked for.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from poel_core.records import Interpretation, SceneObject

from .vocabulary import (
    ALL_WORDS,
    COLOUR_SYNONYMS,
    EXCLUSION_MARKERS,
    GENERIC,
    INCLUSION_MARKERS,
    KIND_SYNONYMS,
)


@dataclass(frozen=True)
class Mention:
    """A noun phrase: colour (or None for any), kind (or None for any), extra words (e.g. 'left')."""

    colour: str | None
    kind: str | None
    words: tuple[str, ...] = ()

    def describe(self) -> str:
        parts = [*self.words, self.colour or "", self.kind or "object"]
        return " ".join(p for p in parts if p)


def _tokens(text: str) -> list[str]:
    return re.findall(r"[a-z]+", text.lower().replace("_", " "))


def _plural_forms(kind: str) -> set[str]:
    return {kind, kind + "s", kind + "es"}


class RuleInterpreter:
    """Deterministic purpose interpreter (no model, no randomness)."""

    name = "rule"

    def __init__(self, **options: object) -> None:
        if options:
            raise TypeError(f"the rule interpreter takes no options, got {sorted(options)}")

    # ----------------------------------------------------------------- public
    def interpret(
        self, purpose: str, objects: Sequence[SceneObject], image: np.ndarray | None = None
    ) -> Interpretation:
        names = tuple(o.name for o in objects)
        colours, kinds, words = self._vocabulary(objects)
        include, exclude = self._clauses(purpose)
        inc_mentions, inc_all = self._mentions(include, colours, kinds, words)
        exc_mentions, exc_all = self._mentions(" ".join(exclude), colours, kinds, words)

        if inc_mentions:
            selected = self._select(inc_mentions, objects)
        elif inc_all or exclude:
            selected = list(names)
        else:
            return Interpretation(
                purpose, (), "no colour, object kind or 'all' in the purpose matches the scene "
                f"(objects: {', '.join(names)})", self.name, matched=False, candidates=names,
            )
        removed = set(self._select(exc_mentions, objects)) if exc_mentions else set()
        if exc_all:
            removed = set(selected)
        relevant = tuple(n for n in names if n in selected and n not in removed)
        what = ", ".join(m.describe() for m in inc_mentions) or "every object"
        rationale = f"the purpose is about: {what}"
        if exc_mentions:
            rationale += f"; excluding: {', '.join(m.describe() for m in exc_mentions)}"
        if not relevant:
            return Interpretation(
                purpose, (), rationale + f"; no object in the scene fits (objects: {', '.join(names)})",
                self.name, matched=False, candidates=names,
            )
        return Interpretation(purpose, relevant, rationale + f" -> {', '.join(relevant)}", self.name,
                              matched=True, candidates=names)

    # ----------------------------------------------------------------- parsing
    @staticmethod
    def _vocabulary(objects: Sequence[SceneObject]) -> tuple[dict[str, str], dict[str, str], set[str]]:
        """Word -> canonical colour / kind for this scene, and other name words ('left')."""
        colours = dict(COLOUR_SYNONYMS)
        kinds = dict(KIND_SYNONYMS)
        words: set[str] = set()
        for o in objects:
            if o.colour:
                colours.setdefault(o.colour.lower(), o.colour.lower())
            if o.kind:
                for form in _plural_forms(o.kind.lower()):
                    kinds.setdefault(form, o.kind.lower())
            for w in _tokens(o.name):
                if w not in colours and w not in kinds:
                    words.add(w)
        return colours, kinds, words

    @staticmethod
    def _clauses(purpose: str) -> tuple[str, list[str]]:
        """Split into the inclusion text and a list of exclusion texts."""
        text = " " + " ".join(_tokens(purpose)) + " "
        markers = sorted(EXCLUSION_MARKERS, key=len, reverse=True)
        pattern = r"\b(" + "|".join(re.escape(m) for m in markers + list(INCLUSION_MARKERS)) + r")\b"
        parts = re.split(pattern, text)
        include, exclude = [parts[0]], []
        mode = "include"
        for i in range(1, len(parts), 2):
            marker, chunk = parts[i], parts[i + 1]
            mode = "include" if marker in INCLUSION_MARKERS else "exclude"
            (include if mode == "include" else exclude).append(chunk)
        return " ".join(include), exclude

    @staticmethod
    def _mentions(
        text: str, colours: dict[str, str], kinds: dict[str, str], words: set[str]
    ) -> tuple[list[Mention], bool]:
        """Noun phrases of a clause, and whether it says 'all'/'everything' without one."""
        pending_colours: list[str] = []
        pending_words: list[str] = []
        mentions: list[Mention] = []
        says_all = False
        for tok in _tokens(text):
            if tok in colours:
                pending_colours.append(colours[tok])
            elif tok in kinds or tok in GENERIC:
                kind = kinds.get(tok)
                for c in pending_colours or [None]:
                    mentions.append(Mention(c, kind, tuple(pending_words)))
                pending_colours, pending_words = [], []
            elif tok in words:
                pending_words.append(tok)
            elif tok in ALL_WORDS:
                says_all = True
        for c in pending_colours:  # "pick up the blue" / "everything except red"
            mentions.append(Mention(c, None, tuple(pending_words)))
        if pending_words and not pending_colours:
            mentions.append(Mention(None, None, tuple(pending_words)))
        return mentions, says_all and not mentions

    @staticmethod
    def _select(mentions: Sequence[Mention], objects: Sequence[SceneObject]) -> list[str]:
        chosen = []
        for o in objects:
            name_words = set(_tokens(o.name))
            for m in mentions:
                if m.colour and m.colour != o.colour.lower():
                    continue
                if m.kind and m.kind != o.kind.lower():
                    continue
                if m.words and not set(m.words) <= name_words:
                    continue
                chosen.append(o.name)
                break
        return chosen
