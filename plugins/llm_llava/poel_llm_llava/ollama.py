"""Ollama's ``/api/chat``: the paper's model as ``llava:7b-v1.5-q4_0``, the answer held to ``format`` (a schema).

Whether the model takes images is asked once from ``/api/show`` (its
``capabilities`` list names ``vision``, older servers list a ``clip``
family or a ``projector_info``); the image then travels base64-encoded in
the user message's ``images`` list.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from poel_core.errors import PoelError

from .chat import ChatReply, Message
from .transport import ServerError, request_json

WHAT = "the Ollama server"


class OllamaChat:
    kind = "ollama"

    def __init__(
        self,
        server: str,
        model: str,
        *,
        timeout: float = 120.0,
        max_tokens: int = 256,
        temperature: float = 0.0,
        seed: int = 0,
        n_ctx: int = 2048,
        vision: str = "auto",
    ) -> None:
        self.base = server.rstrip("/")
        self.model_name = model
        self.timeout = timeout
        self.options = {"temperature": temperature, "seed": seed, "num_predict": max_tokens, "num_ctx": n_ctx}
        self.info = self._show()
        self.takes_images = vision == "true" or (vision == "auto" and _has_vision(self.info))

    def _show(self) -> dict[str, Any]:
        """Model metadata; also the check that the server is up and has the model."""
        try:
            return request_json(f"{self.base}/api/show", {"model": self.model_name}, what=WHAT,
                                timeout=self.timeout, hint="start it with 'ollama serve'")
        except ServerError as exc:
            if exc.status == 404:
                raise PoelError(f"the Ollama server at {self.base} has no model {self.model_name!r}: {exc.detail}",
                                f"pull it with: ollama pull {self.model_name}") from None
            raise

    def chat(self, messages: Sequence[Message], schema: dict[str, Any], image_png: str | None) -> ChatReply:
        chat: list[dict[str, Any]] = [dict(m) for m in messages]
        if image_png is not None and self.takes_images:
            chat[-1]["images"] = [image_png]
        payload = {"model": self.model_name, "messages": chat, "format": schema, "stream": False,
                   "options": self.options}
        start = time.perf_counter()
        out = request_json(f"{self.base}/api/chat", payload, what=WHAT, timeout=self.timeout,
                           hint=f"check 'ollama ps' and that {self.model_name!r} is pulled")
        seconds = time.perf_counter() - start
        message = out.get("message")
        if not isinstance(message, dict):
            raise PoelError(f"{WHAT} at {self.base} answered without a message: {str(out)[:200]}",
                            "check that --set interpreter.api=ollama matches the server")
        return ChatReply(
            text=message.get("content") or "",
            model=out.get("model") or self.model_name,
            finish_reason=out.get("done_reason"),
            seconds=seconds,
            prompt_tokens=out.get("prompt_eval_count"),
            completion_tokens=out.get("eval_count"),
        )

    def close(self) -> None:
        """Nothing to free here: the server owns the model."""


def _has_vision(info: dict[str, Any]) -> bool:
    capabilities = info.get("capabilities") or []
    families = (info.get("details") or {}).get("families") or []
    return "vision" in capabilities or "clip" in families or bool(info.get("projector_info"))
