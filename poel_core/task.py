"""What a task offers (a structural protocol), and how the kernel finds one: by name, through the registry.

The kernel holds no scene: it asks for the task by name (``DEFAULT_TASK``
unless ``--task`` or a run's ``run.json`` names another) and passes
``task.scene`` to what needs it. A goal (an item of ``task.goals(scene)``)
has ``name``, ``category`` (one of ``task.categories``), ``object``,
``description``, ``target_state(scene) -> SimState``, ``success(state, scene) -> bool`` and optionally
``distance``/``arm_distance(state, scene) -> float`` (how far from success, the arm's error; recorded if present).
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

from .registry import Registry, get_registry

#: The task of every command that names none, and of every run recorded before runs named theirs.
DEFAULT_TASK = "tabletop"


@runtime_checkable
class Task(Protocol):
    """A scene, its goals, its purpose labels and its environment."""

    name: str
    scene: Any  # what a simulator's factory receives as ``scene=``; ``scene.objects`` are the detectable objects
    categories: tuple[str, ...]  # every goal category, in report order (a goal's ``category``)
    labels: Any  # proximity(ee (..., 3), objects (..., K, 3)), lifting(objects, initial_heights): (..., K) bool

    def goals(self, scene: Any = None) -> Sequence[Any]:
        """The evaluation goals on ``scene`` (None: ``self.scene``), in a fixed order."""

    def goal_images(self, sim: Any, goals: Sequence[Any], size: int | None = None) -> dict[str, Any]:
        """Goal name -> (size, size, 3) uint8 image of ``sim`` set to the goal's target state."""

    def make_env(self, sim: Any, **kwargs: Any) -> Any:
        """The Gymnasium environment over ``sim`` (a simulator, or a simulator backend's name)."""


_TASKS: weakref.WeakKeyDictionary[Registry, dict[str, Any]] = weakref.WeakKeyDictionary()


def get_task(name: str = DEFAULT_TASK, registry: Registry | None = None) -> Task:
    """The task ``name`` from the registry, built once per registry; an unknown name lists the installed ones."""
    reg = registry if registry is not None else get_registry()
    built = _TASKS.setdefault(reg, {})
    if name not in built:
        built[name] = reg.create("task", name)
    return built[name]
