"""The spoken-purpose test set: phrasings with the objects each one is about.

It is data shipped with the package (``data/phrases.json``) so that the
tests and ``poel bench speech`` measure the same sentences. ``relevant``
names objects of the core's default scene. Distractors (sentences that are
not purposes) measure how often a recogniser refuses what it should;
free phrases are purposes in everyday words outside the scene grammar.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources

from .grammar import words_of


@dataclass(frozen=True)
class Phrase:
    """A purpose sentence as written (punctuation gives the synthetic voice its pauses)."""

    text: str
    relevant: tuple[str, ...]
    free: bool = False  # in the user's own words, outside the scene grammar

    @property
    def words(self) -> list[str]:
        """The words a recogniser should return."""
        return words_of(self.text)


def _data() -> dict:
    return json.loads(resources.files(__package__).joinpath("data/phrases.json").read_text())


def load_phrases() -> list[Phrase]:
    """Every phrasing of the set, in file order."""
    return [Phrase(p["text"], tuple(p["relevant"])) for p in _data()["phrases"]]


def load_free_phrases() -> list[Phrase]:
    """Purposes in everyday words that the scene grammar does not contain."""
    return [Phrase(p["text"], tuple(p["relevant"]), free=True) for p in _data()["free_phrases"]]


def load_distractors() -> list[str]:
    """Sentences that are not purposes about the scene (a scene-mode recogniser should refuse them)."""
    return list(_data()["distractors"])
