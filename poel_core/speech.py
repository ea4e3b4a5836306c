"""What a speech-to-text backend offers, and the scene vocabulary that constrains it."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Protocol, runtime_checkable

from .records import Purpose, SceneObject

#: Words of purpose sentences, for offline recognisers' grammars with the scene's words: frames, actions, verbs
#: with a destination ("put ... in"), places, exclusions, pronouns for a noun said first ("the cube, lift it").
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
    """Words a purpose about these objects may use (colours, kinds, plurals), then the objects' names ("red cube").

    The names let a grammar admit only the scene's colour-kind pairs: with no red box, "the red box" is no purpose."""
    words = [w for o in objects for w in (o.colour, o.kind, o.kind + ("es" if o.kind.endswith("x") else "s")) if w]
    words += ["objects", "object", "things", "everything", "all", "the", "except", "not", "and"]
    return list(dict.fromkeys(words + [f"{o.colour} {o.kind}" for o in objects if o.colour and o.kind]))  # in order
