"""What every model backend does: one constrained chat turn -> the raw reply and its cost.

Backends differ only in transport (llama.cpp in process, Ollama, an
OpenAI-compatible server); prompting, parsing, retrying and falling back
live in :mod:`poel_llm_llava.interpreter`, so all three behave alike.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

#: One chat message: {"role": "system" | "user" | "assistant", "content": str}.
Message = dict[str, str]


@dataclass(frozen=True)
class ChatReply:
    """The model's raw text and what it cost (tokens are None when the backend does not say)."""

    text: str
    model: str
    finish_reason: str | None = None
    seconds: float = 0.0
    prompt_tokens: int | None = None
    completion_tokens: int | None = None


class ChatBackend(Protocol):
    """A model that answers one chat turn under a JSON schema."""

    kind: str  # "local" | "ollama" | "openai"
    model_name: str
    takes_images: bool

    def chat(self, messages: Sequence[Message], schema: dict[str, Any], image_png: str | None) -> ChatReply:
        """``image_png`` is a base64 PNG attached to the last user message (only when takes_images)."""
        ...

    def close(self) -> None: ...
