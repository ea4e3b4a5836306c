"""POEL core: hook specs, plugin registry, scene and goal data, CLI.

Plugins import what they need from here::

    from poel_core import hookimpl, SimulatorBackend
"""

from __future__ import annotations

from .errors import ConfigError, PoelError, UnknownBackendError
from .hookspecs import hookimpl, hookspec
from .records import (
    AgentBackend,
    CameraParams,
    Detection,
    DetectorBackend,
    Frame,
    Interpretation,
    InterpreterBackend,
    Option,
    Purpose,
    RewardBackend,
    SceneObject,
    SimulatorBackend,
    SpeechBackend,
)
from .registry import create, get_registry

__version__ = "0.1.0"

__all__ = [
    "AgentBackend",
    "CameraParams",
    "ConfigError",
    "Detection",
    "DetectorBackend",
    "Frame",
    "Interpretation",
    "InterpreterBackend",
    "Option",
    "PoelError",
    "Purpose",
    "RewardBackend",
    "SceneObject",
    "SimulatorBackend",
    "SpeechBackend",
    "UnknownBackendError",
    "create",
    "get_registry",
    "hookimpl",
    "hookspec",
]


def _register_env() -> None:
    try:
        from .env import register
    except ImportError:  # gymnasium missing: the env is unavailable, the rest works
        return
    register()


_register_env()
