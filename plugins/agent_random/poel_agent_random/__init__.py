"""The ``random`` agent: uniform random actions in every mode."""

from .agent import RandomAgent

__all__ = ["RandomAgent"]
