"""What a purpose interpreter offers, and the checks every interpreter's output passes.

The factory is called as ``factory(**options)`` with the options declared in
its record (``--set interpreter.<name>=VALUE``, e.g. ``interpreter.model=PATH``);
a backend that reads environment variables declares them as each option's
``env`` fallback, so a run saves what it used in ``run.json``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from .records import Interpretation, SceneObject


@runtime_checkable
class Interpreter(Protocol):
    """Purpose + detected objects (+ the scene image) -> which objects serve the purpose.

    ``objects`` are the detected objects in the detector's order (``name``,
    ``colour``, ``kind``, ``size`` in metres). ``image`` is the scene camera's
    (H, W, 3) uint8 RGB frame when the caller has one; text-only
    interpreters ignore it. ``Interpretation.interpreter`` names the backend
    that answered and ``model`` the model, if any. The result must name only objects from
    ``objects`` and must set ``matched=False`` rather than return an empty
    selection as if it were an answer.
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
