"""The ``pybullet`` simulator backend: the core's tabletop scene in PyBullet."""

from .sim import PyBulletSim

__all__ = ["PyBulletSim"]
