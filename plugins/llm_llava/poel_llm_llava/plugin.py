"""Entry point of the ``llava`` plugin: the interpreter backend and ``poel bench interpreter``."""

from __future__ import annotations

import dataclasses

from poel_core import InterpreterBackend, hookimpl
from poel_core.records import Option

from . import settings as _settings

#: What each option of :class:`~poel_llm_llava.settings.Settings` does, for ``poel plugins``.
HELP = {
    "model": "GGUF file to run in process (or 'smollm2'), or the server's model name with server",
    "mmproj": "CLIP projector GGUF of an in-process LLaVA model (the image encoder)",
    "server": "URL of an Ollama or OpenAI-compatible server, e.g. http://127.0.0.1:11434",
    "api": "the server's API (default: guessed from the port)",
    "api_key": "bearer token for an OpenAI-compatible server that wants one",
    "timeout": "seconds per server request",
    "max_tokens": "tokens of the answer at most",
    "temperature": "sampling temperature (0: greedy)",
    "seed": "sampling seed",
    "n_ctx": "context length of an in-process model (LLaVA-1.5 spends 576 tokens on the image)",
    "n_threads": "threads of an in-process model (0: half the logical cores)",
    "n_gpu_layers": "layers offloaded to a GPU by llama.cpp",
    "chat_format": "llama.cpp chat format for a text GGUF (default: the model's own template)",
    "retries": "extra attempts after an invalid or empty answer",
    "on_failure": "what happens when the model gives no valid answer",
    "fallback": "the interpreter asked when the model gives no valid answer",
    "vision": "attach the scene image",
    "image_size": "the image is resized to this square (LLaVA-1.5's CLIP input)",
    "response_format": "how an OpenAI-compatible server is held to the answer's schema",
}
CHOICES = {"api": _settings.APIS, "on_failure": _settings.ON_FAILURE, "vision": ("auto", "true", "false"),
           "response_format": _settings.RESPONSE_FORMATS}
_TYPES = {"str": str, "int": int, "float": float, "bool": bool}


def options() -> tuple[Option, ...]:
    """The declared options: one per field of ``Settings``, so the record and the settings cannot drift."""
    out = []
    for f in dataclasses.fields(_settings.Settings):
        kind = _TYPES.get(str(f.type).split("|")[0].strip(), str)
        out.append(Option(f.name, kind, f.default, HELP.get(f.name, ""), CHOICES.get(f.name, ()),
                          _settings.ENV.get(f.name, "")))
    return tuple(out)


def _make(**options: object):
    from .interpreter import LlavaInterpreter

    return LlavaInterpreter(**options)


@hookimpl
def poel_interpreters():
    return [
        InterpreterBackend(
            "llava",
            _make,
            "vision-language model (LLaVA-1.5 GGUF in process, Ollama or OpenAI-compatible server), "
            "schema-constrained JSON answers",
            {"text", "image", "offline"},
            options(),
        )
    ]


@hookimpl
def poel_commands(register):
    from . import bench

    register("bench interpreter", "load time and latency per interpretation of each configured LLaVA backend",
             bench.configure, bench.run)
