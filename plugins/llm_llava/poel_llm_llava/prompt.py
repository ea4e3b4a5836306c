"""The question put to the model, the JSON schema its answer must follow, and the image it sees.

The schema makes the object names an enum of the detected objects, so a
constrained decoder (llama.cpp grammar, Ollama ``format``, OpenAI
``response_format``) cannot name an object that is not on the table. The
rationale comes first so the model states its reading of the purpose
before it commits to names.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

SYSTEM = (
    "You are the purpose interpreter of a robot arm that learns by playing with objects on a table. "
    "The user states a purpose; you say which of the detected objects the purpose is about. "
    "Answer with a JSON object only: a one-sentence \"rationale\" and the list \"relevant\" of the "
    "names of the objects that serve the purpose, exactly as written in the object list. "
    "A purpose may be about several objects (\"stack the green cube on the blue one\": both are relevant) "
    "or about all but some (\"anything but the red cube\": every object except the red cube). "
    "If the purpose is about none of the objects, give an empty list and say why."
)

RATIONALE_MAX_CHARS = 240  # one sentence; also bounds the tokens a weak model can ramble


@dataclass(frozen=True)
class ObjectView:
    """What the prompt says about one object: name, colour, kind, size (m) and position (m) if known."""

    name: str
    colour: str = ""
    kind: str = ""
    size: tuple[float, float, float] | None = None
    position: tuple[float, float, float] | None = None

    def describe(self) -> str:
        what = " ".join(w for w in (self.colour, self.kind) if w) or "object"
        parts = [f"- {self.name}: {what}"]
        if self.size and any(self.size):
            parts.append(f"size {' x '.join(f'{s * 100:.0f}' for s in self.size)} cm")
        if self.position is not None:
            x, y, z = self.position
            parts.append(f"at x={x:.2f} y={y:.2f} z={z:.2f} m")
        return ", ".join(parts)


def object_views(objects: Sequence[Any], positions: Mapping[str, Sequence[float]] | None = None) -> list[ObjectView]:
    """Scene objects or detections -> prompt views; ``positions`` (name -> xyz) adds where they are."""
    positions = positions or {}
    views = []
    for o in objects:
        name = getattr(o, "name", None) or getattr(o, "label", "")
        size = getattr(o, "size", None)
        position = positions.get(name, getattr(o, "position", None))
        views.append(ObjectView(
            name=name,
            colour=getattr(o, "colour", "") or "",
            kind=getattr(o, "kind", "") or "",
            size=tuple(float(s) for s in size) if size is not None else None,
            position=tuple(float(p) for p in position) if position is not None else None,
        ))
    return views


def answer_schema(names: Sequence[str]) -> dict[str, Any]:
    """JSON schema of the answer: {"rationale": str, "relevant": [enum of names]}."""
    return {
        "type": "object",
        "properties": {
            "rationale": {"type": "string", "minLength": 1, "maxLength": RATIONALE_MAX_CHARS},
            "relevant": {
                "type": "array",
                "items": {"type": "string", "enum": list(names)},
                "maxItems": len(names),
            },
        },
        "required": ["rationale", "relevant"],
        "additionalProperties": False,
    }


def user_message(purpose: str, views: Sequence[ObjectView], with_image: bool) -> str:
    lines = [f"Purpose: \"{purpose.strip()}\"", "", "Detected objects:"]
    lines += [v.describe() for v in views]
    if with_image:
        lines += ["", "The image shows the table from the robot's camera."]
    lines += ["", "Which objects serve the purpose? Give the rationale, then the relevant object names "
                  "([] if none)."]
    return "\n".join(lines)


def correction(problem: str, names: Sequence[str]) -> str:
    """The follow-up after an invalid answer: say what was wrong and what is allowed."""
    return (f"That answer is not usable: {problem}. Reply again with only the JSON object "
            f"{{\"rationale\": \"...\", \"relevant\": [...]}}, using only these names: {', '.join(names)}.")


def encode_image(image: np.ndarray, size: int) -> str:
    """(H, W, 3) uint8 -> base64 PNG of a ``size`` x ``size`` square (nearest-neighbour: keeps edges crisp)."""
    from PIL import Image

    arr = np.asarray(image)
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.dtype != np.uint8:
        raise ValueError(f"image must be (H, W, 3) uint8, got {arr.shape} {arr.dtype}")
    picture = Image.fromarray(arr, "RGB")
    if size and picture.size != (size, size):
        picture = picture.resize((size, size), Image.Resampling.NEAREST)
    buf = io.BytesIO()
    picture.save(buf, format="PNG")
    return base64.b64encode(buf.getvalue()).decode("ascii")
