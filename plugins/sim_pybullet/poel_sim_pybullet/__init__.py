"""The ``pybullet`` simulator backend: the core's tabletop scene in PyBullet.

``PyBulletSim`` is imported lazily: loading the plugin (for ``poel plugins``
or any CLI command) must not import pybullet, which is slow and prints its
build banner.
"""

from __future__ import annotations

from typing import Any

__all__ = ["PyBulletSim"]


def __getattr__(name: str) -> Any:
    if name == "PyBulletSim":
        from .sim import PyBulletSim

        return PyBulletSim
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
