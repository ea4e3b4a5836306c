"""Entry point of the ``pybullet`` simulator plugin."""

from __future__ import annotations

from poel_core import SimulatorBackend, hookimpl
from poel_core.records import Option

CAPABILITIES = {"depth", "segmentation", "set_state"}

#: ``--set sim.<name>=V`` (the values of ``sim.VISUALS`` are repeated here: the record must not import pybullet).
OPTIONS = (
    Option("solver_iterations", int, 50, "PyBullet constraint-solver iterations per substep"),
    Option("visual", str, "lowpoly", "robot meshes: lowpoly (fast rendering) or full (the original meshes)",
           ("lowpoly", "full")),
)


def _make(**options: object):
    from .sim import PyBulletSim  # pybullet is imported only when the backend is used

    return PyBulletSim(**options)


@hookimpl
def poel_simulators():
    return [
        SimulatorBackend(
            "pybullet",
            _make,
            "PyBullet (headless): Kuka iiwa + gripper, 3 cubes, 2 open boxes; tiny renderer",
            CAPABILITIES,
            OPTIONS,
        )
    ]
