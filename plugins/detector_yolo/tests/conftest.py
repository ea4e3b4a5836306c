"""Shared fixtures: real simulators, created once per module."""

from __future__ import annotations

import pytest

from poel_core.registry import create


@pytest.fixture(scope="module")
def pybullet():
    sim = create("simulator", "pybullet")
    yield sim
    sim.close()


class Borrowed:
    """A simulator lent to code that closes what it is given, without letting it close this one."""

    def __init__(self, sim):
        self._sim = sim

    def __getattr__(self, name):
        return getattr(self._sim, name)

    def close(self):
        pass


@pytest.fixture
def lend(pybullet):
    """``make_simulator`` for the dataset writer that hands out the module's PyBullet."""
    return lambda name: Borrowed(pybullet)
