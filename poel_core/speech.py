"""What a speech-to-text backend offers, and the scene vocabulary that constrains it."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Protocol, runtime_checkable

from .records import Purpose, SceneObject

#: The words of purpose sentences, from which offline recognisers build a grammar with the scene's words:
#: frames, actions, verbs with a destination ("put ... in"), its prepositions, exclusions ("except"),
#: and pronouns for a noun phrase said first ("the blue cube, pick it up").
PURPOSE_VERBS = ("learn to", "")
PURPOSE_ACTIONS = ("manipulate", "pick up", "lift", "push", "move", "grasp", "reach", "touch", "play with")
PURPOSE_PLACEMENTS = ("put", "sort", "stack")
PURPOSE_PLACES = ("in", "into", "inside", "on", "onto", "next to")
PURPOSE_EXCLUSIONS = ("except", "except for", "but not", "not", "apart from", "other than")
PURPOSE_PRONOUNS = ("it", "them")


@runtime_checkable
class SpeechToText(Protocol):
    """Audio (a WAV/FLAC/AIFF path) -> a :class:`Purpose` (``source="speech"``, ``confidence`` in [0, 1] or None).

    ``vocabulary`` lists scene words to favour; an utterance not understood is an error, not an empty text.
    """

    name: str

    def transcribe(self, audio: str | Path, vocabulary: Sequence[str] | None = None) -> Purpose: ...


def scene_vocabulary(objects: Sequence[SceneObject]) -> list[str]:
    """Words a purpose about these objects is likely to use (colours, kinds, plurals)."""
    words = [w for o in objects for w in (o.colour, o.kind, o.kind + ("es" if o.kind.endswith("x") else "s")) if w]
    return list(dict.fromkeys([*words, "objects", "object", "things", "everything", "all", "the", "except", "not",
                               "and"]))  # each word once, in first-seen order
