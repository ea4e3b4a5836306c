"""What a purpose interpreter offers (``factory(**options)``), and the checks every interpreter's output passes."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from .records import Interpretation, SceneObject


@runtime_checkable
class Interpreter(Protocol):
    """Purpose + detected objects (in the detector's order) + the (H, W, 3) uint8 frame or None -> Interpretation.

    The result names only objects of ``objects``, sets ``matched=False``
    rather than return an empty selection, and names the backend that
    answered (``interpreter``) and its ``model``, if any.
    """

    name: str

    def interpret(
        self, purpose: str, objects: Sequence[SceneObject], image: np.ndarray | None = None
    ) -> Interpretation: ...


def validate(result: Interpretation, objects: Sequence[SceneObject]) -> list[str]:
    """Problems with an interpreter's answer (empty list when it is well formed)."""
    stray = [n for n in result.relevant if n not in {o.name for o in objects}]
    rules = [(bool(stray), f"names objects not in the scene: {stray}"),  # (broken, what is wrong)
             (len(set(result.relevant)) != len(result.relevant), "names an object twice"),
             (result.matched and not result.relevant, "matched=True with no relevant objects"),
             (not result.matched and bool(result.relevant), "matched=False but relevant objects given"),
             (not result.rationale.strip(), "empty rationale"),
             (not result.interpreter, "does not say which interpreter answered")]
    return [problem for broken, problem in rules if broken]
