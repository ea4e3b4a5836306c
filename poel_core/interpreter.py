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
    problems = []
    valid = {o.name for o in objects}
    stray = [n for n in result.relevant if n not in valid]
    if stray:
        problems.append(f"names objects not in the scene: {stray}")
    if len(set(result.relevant)) != len(result.relevant):
        problems.append("names an object twice")
    if result.matched and not result.relevant:
        problems.append("matched=True with no relevant objects")
    if not result.matched and result.relevant:
        problems.append("matched=False but relevant objects given")
    if not result.rationale.strip():
        problems.append("empty rationale")
    if not result.interpreter:
        problems.append("does not say which interpreter answered")
    return problems
