"""Parse and check a model's raw answer; every way it can be unusable has a one-line reason.

Constrained decoding makes most of these impossible for llama.cpp, but a
server may ignore the schema (an old llamafile, vLLM without guided
decoding) and any backend can stop at ``max_tokens`` mid-string, so the
answer is checked the same way whoever produced it.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass


class InvalidAnswer(ValueError):
    """The model's text is not a usable answer; ``str(exc)`` says why."""


@dataclass(frozen=True)
class Answer:
    """A checked answer: relevant names in scene order, and the model's rationale."""

    relevant: tuple[str, ...]
    rationale: str


def parse_answer(text: str, names: Sequence[str], finish_reason: str | None = None) -> Answer:
    """Raw model text -> :class:`Answer`, or :class:`InvalidAnswer` naming the first problem."""
    if not text or not text.strip():
        raise InvalidAnswer("the answer is empty")
    if finish_reason == "length":
        raise InvalidAnswer("the answer was cut off at max_tokens")
    body = _strip_fence(text.strip())
    try:
        data = json.loads(body)
    except json.JSONDecodeError as exc:
        raise InvalidAnswer(f"the answer is not JSON ({exc.msg} at character {exc.pos})") from None
    if not isinstance(data, dict):
        raise InvalidAnswer(f"the answer is a JSON {type(data).__name__}, not an object")
    rationale = data.get("rationale")
    relevant = data.get("relevant")
    if not isinstance(rationale, str) or not rationale.strip():
        raise InvalidAnswer("the answer has no rationale")
    if not isinstance(relevant, list) or not all(isinstance(n, str) for n in relevant):
        raise InvalidAnswer("'relevant' is not a list of object names")
    stray = [n for n in relevant if n not in names]
    if stray:
        raise InvalidAnswer(f"the answer names objects that were not detected: {stray}")
    chosen = set(relevant)  # a repeated name is harmless: it selects the object once
    return Answer(tuple(n for n in names if n in chosen), " ".join(rationale.split()))


def _strip_fence(text: str) -> str:
    """Unconstrained chat models like to wrap JSON in a ```json fence; accept that."""
    if text.startswith("```"):
        lines = text.splitlines()[1:]
        if lines and lines[-1].strip().startswith("```"):
            lines = lines[:-1]
        return "\n".join(lines)
    return text
