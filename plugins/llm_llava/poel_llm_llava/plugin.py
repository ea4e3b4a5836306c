"""Entry point of the ``llava`` plugin: the interpreter backend and ``poel bench interpreter``."""

from __future__ import annotations

from poel_core import InterpreterBackend, hookimpl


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
        )
    ]


@hookimpl
def poel_commands(register):
    from . import bench

    register("bench interpreter", "load time and latency per interpretation of each configured LLaVA backend",
             bench.configure, bench.run)
