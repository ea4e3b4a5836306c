"""Entry point of the ``mujoco`` simulator plugin (light: MuJoCo is imported by the factory)."""

from __future__ import annotations

from poel_core import SimulatorBackend, hookimpl
from poel_core.errors import missing_dependency

CAPABILITIES = frozenset({"depth", "segmentation", "set_state"})


def _make(**options: object):
    from . import gl

    gl.select()  # MUJOCO_GL must be chosen before mujoco is imported
    try:
        from .simulator import MujocoSimulator
    except ImportError as exc:
        raise missing_dependency("mujoco", "sim_mujoco", exc) from exc
    return MujocoSimulator(**options)


@hookimpl
def poel_simulators():
    return [
        SimulatorBackend(
            "mujoco",
            _make,
            "MuJoCo: MJCF built from the scene data, headless EGL/OSMesa rendering, depth and segmentation",
            CAPABILITIES,
        )
    ]
