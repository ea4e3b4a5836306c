"""The ``disagreement`` intrinsic reward: Plan2Explore's ensemble disagreement."""

from .ensemble import Disagreement, Ensemble

__all__ = ["Disagreement", "Ensemble"]
