"""The ``llava`` purpose interpreter: ask the model, check the answer, retry once, then fall back or fail.

The model is asked through one of three chat backends (in process, Ollama,
OpenAI-compatible) with the same prompt and schema. An answer that does not
parse or names an undetected object is shown back to the model with what
was wrong (``retries`` times, default once). If it still fails, the
configured fallback interpreter (``rule``, found by name through the
registry) answers and a warning is logged, or, with ``on_failure=error``,
the call raises, for runs where a silent substitute would be worse than a
stop.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from poel_core.errors import ConfigError, PoelError
from poel_core.records import Interpretation, SceneObject

from . import prompt
from .answer import InvalidAnswer, parse_answer
from .chat import ChatBackend, ChatReply, Message
from .settings import OLLAMA_DEFAULT_MODEL, Settings

log = logging.getLogger("poel_llm_llava")


@dataclass
class AskStats:
    """How the last ``interpret`` call went (read by ``poel bench interpreter``)."""

    attempts: int = 0
    seconds: float = 0.0
    prompt_tokens: int = 0  # of the last attempt: with an image, its image tokens are counted here
    completion_tokens: int = 0
    fell_back: bool = False
    problems: list[str] = field(default_factory=list)


def open_backend(settings: Settings) -> ChatBackend:
    """Load the in-process model or connect to the server the settings name."""
    s = settings
    if s.backend == "local":
        from .local import LocalChat

        return LocalChat(s.model_path(), s.mmproj_path(), n_ctx=s.n_ctx, n_threads=s.threads,
                         n_gpu_layers=s.n_gpu_layers, seed=s.seed, max_tokens=s.max_tokens,
                         temperature=s.temperature, chat_format=s.chat_format)
    if s.backend == "ollama":
        from .ollama import OllamaChat

        return OllamaChat(s.server or "", s.model or OLLAMA_DEFAULT_MODEL, timeout=s.timeout,
                          max_tokens=s.max_tokens, temperature=s.temperature, seed=s.seed, n_ctx=s.n_ctx,
                          vision=s.vision)
    from .openai import OpenAIChat

    return OpenAIChat(s.server or "", s.model, api_key=s.api_key, timeout=s.timeout, max_tokens=s.max_tokens,
                      temperature=s.temperature, seed=s.seed, vision=s.vision, response_format=s.response_format)


class LlavaInterpreter:
    """Purpose + detected objects (+ camera image) -> relevant objects, answered by a vision-language model."""

    name = "llava"

    def __init__(self, settings: Settings | None = None, **options: Any) -> None:
        if settings is not None and options:
            raise TypeError("pass either a Settings record or keyword options, not both")
        self.settings = settings or Settings.from_options(**options)
        if self.settings.on_failure == "fallback":
            self._check_fallback()
        start = time.perf_counter()
        self.chat = open_backend(self.settings)
        self.load_seconds = time.perf_counter() - start
        self.last = AskStats()

    @property
    def model_name(self) -> str:
        return self.chat.model_name

    @property
    def takes_images(self) -> bool:
        return self.chat.takes_images

    # ------------------------------------------------------------------ asking
    def interpret(
        self,
        purpose: str,
        objects: Sequence[Any],
        image: np.ndarray | None = None,
        positions: Mapping[str, Sequence[float]] | None = None,
    ) -> Interpretation:
        """``objects`` are SceneObjects or Detections; ``image`` is (H, W, 3) uint8; ``positions`` name -> xyz (m)."""
        views = prompt.object_views(objects, positions)
        names = tuple(dict.fromkeys(v.name for v in views))
        self.last = AskStats()
        if not names:
            return Interpretation(purpose, (), "no objects were detected, so none can serve the purpose",
                                  self.name, matched=False)
        with_image = image is not None and self.chat.takes_images
        image_png = prompt.encode_image(image, self.settings.image_size) if with_image else None
        messages: list[Message] = [
            {"role": "system", "content": prompt.SYSTEM},
            {"role": "user", "content": prompt.user_message(purpose, views, with_image)},
        ]
        schema = prompt.answer_schema(names)
        failed: list[ChatReply] = []
        for _ in range(1 + self.settings.retries):
            reply = self.chat.chat(messages, schema, image_png)
            self._count(reply)
            try:
                answer = parse_answer(reply.text, names, reply.finish_reason)
            except InvalidAnswer as exc:
                self.last.problems.append(str(exc))
                failed.append(reply)
                messages = [*messages, {"role": "assistant", "content": reply.text},
                            {"role": "user", "content": prompt.correction(str(exc), names)}]
                continue
            return Interpretation(purpose, answer.relevant, answer.rationale, self.name,
                                  matched=bool(answer.relevant), candidates=names, raw=reply.text, model=reply.model)
        return self._give_up(purpose, views, image, failed)

    def _count(self, reply: ChatReply) -> None:
        self.last.attempts += 1
        self.last.seconds += reply.seconds
        self.last.completion_tokens += reply.completion_tokens or 0
        self.last.prompt_tokens = reply.prompt_tokens or 0

    # ------------------------------------------------------------------ failing
    def _give_up(
        self, purpose: str, views: Sequence[prompt.ObjectView], image: np.ndarray | None, failed: list[ChatReply]
    ) -> Interpretation:
        model = failed[-1].model if failed else self.model_name
        problems = "; ".join(f"attempt {i + 1}: {p}" for i, p in enumerate(self.last.problems))
        summary = f"{model} gave no valid answer in {len(failed)} attempts ({problems})"
        if self.settings.on_failure == "error":
            raise PoelError(summary, "raise --set interpreter.max_tokens=N, use a stronger model, "
                                     "or let another interpreter answer with --set interpreter.on_failure=fallback")
        log.warning("%s; the %r interpreter answers instead", summary, self.settings.fallback)
        from poel_core.registry import get_registry

        fallback = get_registry().create("interpreter", self.settings.fallback)
        scene = [SceneObject(v.name, v.colour, v.kind, v.size or (0.0, 0.0, 0.0)) for v in views]
        result = fallback.interpret(purpose, scene, image)
        self.last.fell_back = True
        return dataclasses.replace(
            result,
            rationale=f"{result.rationale} [fallback: {summary}]",
            raw="\n---\n".join(r.text for r in failed),
        )

    def _check_fallback(self) -> None:
        """An unknown fallback name fails at construction, not in the middle of a run."""
        if self.settings.fallback == self.name:
            raise ConfigError("the llava interpreter cannot fall back to itself", "use --set interpreter.fallback=rule")
        from poel_core.registry import get_registry

        get_registry().get("interpreter", self.settings.fallback)

    def close(self) -> None:
        self.chat.close()
