"""What a task offers (a structural protocol), and how the kernel finds one: by name, through the registry.

A task is the world a run learns in: the scene every simulator builds, the
evaluation goals and their categories, and the Gymnasium environment over a
simulator. The kernel holds no scene: it asks the registry for the task by
name (``DEFAULT_TASK`` unless ``--task`` says otherwise) and passes
``task.scene`` explicitly to what needs it. The paper's tabletop is the
``poel-task-tabletop`` package; a second task is one more package with a
``poel_tasks`` hook.

A goal (an item of ``task.goals(scene)``) has ``name``, ``category`` (one of
``task.categories``), ``object``, ``description``,
``target_state(scene) -> SimState`` and ``success(state, scene) -> bool``.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

from .registry import Registry, get_registry

#: The task of every command that names none: the paper's tabletop.
DEFAULT_TASK = "tabletop"


@runtime_checkable
class Task(Protocol):
    """A scene, its goals and its environment."""

    name: str
    scene: Any  # what a simulator's factory receives as ``scene=``; ``scene.objects`` are the detectable objects
    categories: tuple[str, ...]  # every goal category, in report order (a goal's ``category``)

    def goals(self, scene: Any = None) -> Sequence[Any]:
        """The evaluation goals on ``scene`` (None: ``self.scene``), in a fixed order."""
        ...

    def make_env(self, sim: Any, **kwargs: Any) -> Any:
        """The Gymnasium environment over ``sim`` (a simulator, or a simulator backend's name)."""
        ...


_TASKS: weakref.WeakKeyDictionary[Registry, dict[str, Any]] = weakref.WeakKeyDictionary()


def get_task(name: str = DEFAULT_TASK, registry: Registry | None = None) -> Task:
    """The task ``name`` from the registry, built once per registry; an unknown name lists the installed ones."""
    reg = registry if registry is not None else get_registry()
    built = _TASKS.setdefault(reg, {})
    if name not in built:
        built[name] = reg.create("task", name)
    return built[name]
