"""Entry point of the ``pybullet`` simulator plugin."""

from __future__ import annotations

from poel_core import SimulatorBackend, hookimpl

CAPABILITIES = {"depth", "segmentation", "set_state"}


def _make(**options: object):
    from .sim import PyBulletSim  # pybullet is imported only when the backend is used

    return PyBulletSim(**options)


@hookimpl
def poel_simulators():
    from poel_core.env import register

    register()  # poel/Tabletop-v0 is usable as soon as a simulator plugin is loaded
    return [
        SimulatorBackend(
            "pybullet",
            _make,
            "PyBullet (headless): Kuka iiwa + gripper, 3 cubes, 2 open boxes; tiny renderer",
            CAPABILITIES,
        )
    ]
