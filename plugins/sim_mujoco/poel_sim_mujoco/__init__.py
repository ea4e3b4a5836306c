"""The ``mujoco`` simulator backend: the POEL tabletop as generated MJCF.

``MujocoSimulator`` is imported lazily so that loading the plugin (listing
backends) neither imports MuJoCo nor probes OpenGL.
"""

from __future__ import annotations

from typing import Any

__all__ = ["MujocoSimulator"]


def __getattr__(name: str) -> Any:
    if name == "MujocoSimulator":
        from .simulator import MujocoSimulator

        return MujocoSimulator
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
