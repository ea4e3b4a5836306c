"""The tabletop task record's object: the scene, its 24 goals and the environment, as :class:`poel_core.task.Task`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from . import labels
from .env import TabletopEnv
from .goals import CATEGORIES, Goal, goal_suite
from .scene import DEFAULT_SCENE, Scene


class TabletopTask:
    """The paper's testbed: ``DEFAULT_SCENE`` (or another :class:`Scene`), its goals and ``TabletopEnv``."""

    name = "tabletop"
    categories = CATEGORIES
    labels = labels  # proximity and lifting over batches, as the reward heads and ``poel diagnose`` compute them

    def __init__(self, scene: Scene = DEFAULT_SCENE) -> None:
        self.scene = scene

    def goals(self, scene: Scene | None = None) -> Sequence[Goal]:
        """The 24 goals on ``scene`` (their arm postures come from its robot through the inverse kinematics)."""
        return goal_suite(scene if scene is not None else self.scene)

    def goal_images(self, sim: Any, goals: Sequence[Goal], size: int | None = None) -> dict[str, np.ndarray]:
        """Goal name -> RGB (H, W, 3) uint8 of ``sim`` set to the goal's target state (``poel goals render``'s)."""
        from .commands import render_goal_images

        return render_goal_images(sim, tuple(goals), size)

    def make_env(self, sim: Any, **kwargs: Any) -> TabletopEnv:
        """``poel/Tabletop-v0`` over ``sim`` (a simulator, or a backend name built on this task's scene)."""
        kwargs.setdefault("scene", getattr(sim, "scene", self.scene))
        return TabletopEnv(sim=sim, **kwargs)
