"""The ``lexa`` agent: LEXA's world model, explorer and achiever in PyTorch."""

from .presets import PRESETS

__all__ = ["PRESETS"]
