"""The ``llava`` purpose interpreter: LLaVA-1.5 (or any GGUF chat model) in process or behind a local server."""

from .interpreter import LlavaInterpreter
from .settings import Settings

__all__ = ["LlavaInterpreter", "Settings"]
