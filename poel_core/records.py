"""Typed records: the backend records plugins yield from their hooks, and the data records between backends.

Data records are frozen dataclasses with ``to_dict``: logged as JSON, read back without executing anything.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

#: The words a boolean option or config value may be written as.
TRUE_WORDS, FALSE_WORDS = {"1", "true", "yes", "on"}, {"0", "false", "no", "off"}


@dataclass(frozen=True)
class Option:
    """One typed keyword option of a backend's factory (``docs/plugins.md``, "Options").

    ``type``: str, int, float or bool; ``default`` None: not set (the factory's
    own default, or the ``env`` variable's value, applies).
    """

    name: str
    type: type = str
    default: Any = None
    help: str = ""
    choices: tuple[Any, ...] = ()
    env: str = ""

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"option name {self.name!r} must be a Python identifier (it becomes a keyword argument)")
        if self.type not in (str, int, float, bool):
            raise ValueError(f"option {self.name!r}: type must be str, int, float or bool, not {self.type!r}")
        object.__setattr__(self, "choices", tuple(self.choices))
        if self.default is not None:
            object.__setattr__(self, "default", self.parse(self.default))

    def parse(self, raw: Any, where: str = "") -> Any:
        """``raw`` (a CLI string, or a JSON value from run.json) as this option's type; ValueError names the fault."""
        where, value = where or self.name, raw
        if self.type is bool and not isinstance(raw, bool):
            if str(raw).strip().lower() not in TRUE_WORDS | FALSE_WORDS:
                raise ValueError(f"{where} expects true or false, got {raw!r}")
            value = str(raw).strip().lower() in TRUE_WORDS
        elif self.type in (int, float):
            try:
                value = float(raw) if not isinstance(raw, bool) else math.nan
            except (TypeError, ValueError):
                value = math.nan
            if not math.isfinite(value) or (self.type is int and not value.is_integer()):
                raise ValueError(f"{where} expects a {'whole ' if self.type is int else ''}number, got {raw!r}")
            value = int(value) if self.type is int else value
        elif self.type is str:
            value = str(raw)
        if self.choices and value not in self.choices:
            raise ValueError(f"{where} is {value!r}; choose one of: {', '.join(map(str, self.choices))}")
        return value

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "type": self.type.__name__, "default": self.default, "help": self.help,
                "choices": list(self.choices), "env": self.env}


@dataclass(frozen=True)
class Backend:
    """One backend a plugin offers: ``factory(**options)`` builds it, with only the declared ``options``."""

    kind: ClassVar[str] = "backend"

    name: str
    factory: Callable[..., Any]
    description: str
    capabilities: frozenset[str] = frozenset()
    options: tuple[Option, ...] = ()

    def __post_init__(self) -> None:
        if not self.name or not self.name.replace("_", "").replace("-", "").isalnum():
            raise ValueError(f"{self.kind} backend name {self.name!r} must be a non-empty identifier "
                             "(letters, digits, '_' or '-')")
        object.__setattr__(self, "capabilities", frozenset(self.capabilities))
        object.__setattr__(self, "options", tuple(self.options))
        for i, opt in enumerate(self.options):
            if not isinstance(opt, Option):
                raise TypeError(f"{self.kind} {self.name!r}: options must be Option records, got {opt!r}")
            if opt.name in (o.name for o in self.options[:i]):
                raise ValueError(f"{self.kind} {self.name!r} declares option {opt.name!r} twice")

    def option(self, name: str) -> Option | None:
        """The declared option ``name``, or None."""
        return next((o for o in self.options if o.name == name), None)


class SimulatorBackend(Backend):
    """A physics simulator that builds the core's scene (see ``poel_core.simulator``)."""

    kind: ClassVar[str] = "simulator"


class DetectorBackend(Backend):
    """An object detector: frame (+ depth and camera) -> list of :class:`Detection`."""

    kind: ClassVar[str] = "detector"


class InterpreterBackend(Backend):
    """A purpose interpreter: purpose + objects (+ image) -> :class:`Interpretation`."""

    kind: ClassVar[str] = "interpreter"


class RewardBackend(Backend):
    """An intrinsic-reward term of the explorer."""

    kind: ClassVar[str] = "reward"


@dataclass(frozen=True)
class AgentBackend(Backend):
    """A learning agent: ``presets`` (name -> a complete run config, plain data), ``trained`` (preset -> agent file).

    ``method(config, choice) -> config`` builds the agent's part of a
    :class:`poel_core.agent.MethodChoice` (None: no explorer, the config is kept).
    """

    kind: ClassVar[str] = "agent"

    presets: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    trained: Mapping[str, Any] = field(default_factory=dict)
    method: Callable[..., Any] | None = None


class SpeechBackend(Backend):
    """A speech-to-text engine: audio -> purpose text."""

    kind: ClassVar[str] = "speech"


class TaskBackend(Backend):
    """A task: the scene simulators build, its evaluation goals and its environment (see ``poel_core.task``)."""

    kind: ClassVar[str] = "task"


BACKEND_TYPES: dict[str, type[Backend]] = {cls.kind: cls for cls in (
    SimulatorBackend, DetectorBackend, InterpreterBackend, RewardBackend, AgentBackend, SpeechBackend, TaskBackend)}


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, frozenset, set)):
        return [_jsonable(v) for v in value]
    return value


class Record:
    """Mixin: JSON-able view of a dataclass."""

    def to_dict(self) -> dict[str, Any]:
        return _jsonable(self)


@dataclass(frozen=True)
class SceneObject(Record):
    """An object of the scene as the interpreter sees it: ``kind`` a noun ("cube"), ``size`` full edges (m, x y z)."""

    name: str
    colour: str
    kind: str
    size: tuple[float, float, float]

    @classmethod
    def named(cls, name: str, scene_objects: Sequence[SceneObject] = ()) -> SceneObject:
        """The object ``name`` of ``scene_objects``, else one read off the name ("yellow_ball" -> yellow, ball)."""
        known = next((o for o in scene_objects if o.name == name), None)
        head, _, tail = name.partition("_")
        return known or cls(name, head if tail else "", tail or head, (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class Detection(Record):
    """One detected object: ``box`` (x0, y0, x1, y1) pixels; ``position`` world centre (m) or None (see detector)."""

    label: str
    box: tuple[float, float, float, float]
    score: float
    position: tuple[float, float, float] | None = None
    colour: str = ""
    kind: str = ""

    def as_scene_object(self, scene_objects: Sequence[SceneObject] = ()) -> SceneObject:
        """The interpreter's input: colour and kind as detected, else as :meth:`SceneObject.named` has them."""
        base = SceneObject.named(self.label, scene_objects)
        return SceneObject(self.label, self.colour or base.colour, self.kind or base.kind, base.size)


@dataclass(frozen=True)
class Purpose(Record):
    """The user's purpose, as text, with where it came from."""

    text: str
    source: str = "text"  # "text" | "speech"
    confidence: float | None = None


@dataclass(frozen=True)
class Interpretation(Record):
    """Which objects serve a purpose, and why; an interpreter that finds none sets ``matched=False`` and says why."""

    purpose: str
    relevant: tuple[str, ...]
    rationale: str
    interpreter: str
    matched: bool = True
    candidates: tuple[str, ...] = ()
    raw: str = ""
    model: str = ""

    def __post_init__(self) -> None:
        unknown = [name for name in self.relevant if self.candidates and name not in self.candidates]
        if unknown:
            raise ValueError(f"interpretation names objects not in the scene: {unknown}")
        if self.matched and not self.relevant:
            raise ValueError("an interpretation with no relevant objects must set matched=False")


@dataclass(frozen=True)
class CameraParams(Record):
    """Pinhole camera: intrinsics ``K`` (3x3, pixels), ``world_to_camera`` (4x4); OpenCV frame (x right, y down)."""

    width: int
    height: int
    K: np.ndarray  # (3, 3)
    world_to_camera: np.ndarray  # (4, 4)

    def project(self, points: np.ndarray) -> np.ndarray:
        """World points (N, 3) -> pixel coordinates (N, 2) and depth, as (N, 3)."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        cam = (self.world_to_camera[:3, :3] @ pts.T + self.world_to_camera[:3, 3:4]).T  # (N, 3)
        uvw = (self.K @ cam.T).T  # (N, 3)
        return np.column_stack([uvw[:, 0] / uvw[:, 2], uvw[:, 1] / uvw[:, 2], cam[:, 2]])

    def unproject(self, u: float, v: float, depth: float) -> np.ndarray:
        """Pixel (u, v) at camera-frame depth z (m) -> world point (3,)."""
        x = (u - self.K[0, 2]) / self.K[0, 0] * depth
        y = (v - self.K[1, 2]) / self.K[1, 1] * depth
        cam = np.array([x, y, depth, 1.0])
        return (np.linalg.inv(self.world_to_camera) @ cam)[:3]


@dataclass
class Frame:
    """A rendered frame (shapes and ids: :mod:`poel_core.simulator`, Rendering); ``seg_ids``: id -> object name."""

    rgb: np.ndarray
    camera: CameraParams
    depth: np.ndarray | None = None
    segmentation: np.ndarray | None = None
    seg_ids: Mapping[int, str] = field(default_factory=dict)

    def mask(self, name: str) -> np.ndarray:
        """Boolean (H, W) mask of one scene object."""
        if self.segmentation is None:
            raise ValueError("this frame was rendered without segmentation")
        ids = [i for i, n in self.seg_ids.items() if n == name]
        return np.isin(self.segmentation, ids)

