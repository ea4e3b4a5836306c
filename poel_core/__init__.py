"""POEL kernel: hook specs, plugin registry, records, backend protocols, options, the CLI skeleton and the kit.

No task and no trainer: the tabletop and the trainer are plugins like every backend.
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
    TaskBackend,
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
    "TaskBackend",
    "UnknownBackendError",
    "create",
    "get_registry",
    "hookimpl",
    "hookspec",
]

