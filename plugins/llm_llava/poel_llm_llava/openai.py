"""OpenAI-compatible ``/v1/chat/completions``: llama.cpp's server, llamafile, vLLM, LM Studio.

Servers disagree on how a schema is passed. The OpenAI standard is
``{"type": "json_schema", "json_schema": {"schema": ...}}``; llama.cpp's
servers (and llama-cpp-python's) take ``{"type": "json_object", "schema":
...}``. ``response_format="auto"`` sends the standard form first and, if
the server rejects it by naming the response format, switches to the
llama.cpp form for the rest of the session.

Servers do not say whether their model takes images, so with
``vision=auto`` the image is attached when the model name says LLaVA (as
llamafile's and llama.cpp's names do); ``vision=true`` forces it.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from poel_core.errors import PoelError

from .chat import ChatReply, Message
from .transport import ServerError, request_json

WHAT = "the OpenAI-compatible server"
VISION_WORDS = ("llava", "vision", "-vl", "bakllava", "moondream", "minicpm-v")


class OpenAIChat:
    kind = "openai"

    def __init__(
        self,
        server: str,
        model: str | None = None,
        *,
        api_key: str | None = None,
        timeout: float = 120.0,
        max_tokens: int = 256,
        temperature: float = 0.0,
        seed: int = 0,
        vision: str = "auto",
        response_format: str = "auto",
    ) -> None:
        base = server.rstrip("/")
        self.base = base if base.endswith("/v1") else base + "/v1"
        self.timeout = timeout
        self.headers = {"Authorization": f"Bearer {api_key}"} if api_key else {}
        self.sampling = {"temperature": temperature, "max_tokens": max_tokens, "seed": seed}
        self.response_format = response_format
        self.model_name = model or self._first_model()
        self.takes_images = vision == "true" or (
            vision == "auto" and any(w in self.model_name.lower() for w in VISION_WORDS)
        )

    def _first_model(self) -> str:
        """The served model's id, from ``/v1/models`` (also the check that the server is up)."""
        out = request_json(f"{self.base}/models", what=WHAT, timeout=self.timeout, headers=self.headers,
                           hint="start the server (llama.cpp server, llamafile, vLLM) "
                                "or check --set interpreter.server=URL")
        models = [m.get("id") for m in out.get("data") or [] if isinstance(m, dict) and m.get("id")]
        if not models:
            raise PoelError(f"{WHAT} at {self.base} lists no models",
                            "pass the model name with --set interpreter.model=NAME")
        return str(models[0])

    def chat(self, messages: Sequence[Message], schema: dict[str, Any], image_png: str | None) -> ChatReply:
        chat: list[dict[str, Any]] = [dict(m) for m in messages]
        if image_png is not None and self.takes_images:
            chat[-1]["content"] = [
                {"type": "text", "text": chat[-1]["content"]},
                {"type": "image_url", "image_url": {"url": f"data:image/png;base64,{image_png}"}},
            ]
        mode = "json_schema" if self.response_format == "auto" else self.response_format
        with_image = image_png is not None and self.takes_images
        start = time.perf_counter()
        try:
            out = self._post(chat, schema, mode, with_image)
        except ServerError as exc:
            if self.response_format != "auto" or not _rejects_format(exc):
                raise
            self.response_format = mode = "json_object"
            out = self._post(chat, schema, mode, with_image)
        if self.response_format == "auto":
            self.response_format = mode  # the standard form worked: keep it
        seconds = time.perf_counter() - start
        try:
            choice = out["choices"][0]
            text = choice["message"].get("content") or ""
        except (KeyError, IndexError, TypeError, AttributeError):
            raise PoelError(f"{WHAT} at {self.base} answered without choices: {str(out)[:200]}",
                            "check that --set interpreter.api=openai matches the server") from None
        usage = out.get("usage") or {}
        return ChatReply(
            text=text,
            model=out.get("model") or self.model_name,
            finish_reason=choice.get("finish_reason"),
            seconds=seconds,
            prompt_tokens=usage.get("prompt_tokens"),
            completion_tokens=usage.get("completion_tokens"),
        )

    def _post(self, chat: list[dict[str, Any]], schema: dict[str, Any], mode: str, with_image: bool) -> dict[str, Any]:
        if mode == "json_schema":
            fmt = {"type": "json_schema", "json_schema": {"name": "interpretation", "schema": schema, "strict": True}}
        else:
            fmt = {"type": "json_object", "schema": schema}
        payload = {"model": self.model_name, "messages": chat, "response_format": fmt, **self.sampling}
        return request_json(f"{self.base}/chat/completions", payload, what=WHAT, timeout=self.timeout,
                            headers=self.headers,
                            hint="if the model cannot take images, pass --set interpreter.vision=false" if with_image
                            else "check the server's log")

    def close(self) -> None:
        """Nothing to free here: the server owns the model."""


def _rejects_format(exc: ServerError) -> bool:
    """A 4xx/5xx that complains about response_format / json_schema (llama-cpp-python answers 500)."""
    text = exc.detail.lower()
    return exc.status in (400, 422, 500) and ("response_format" in text or "json_schema" in text
                                              or "json_object" in text)
