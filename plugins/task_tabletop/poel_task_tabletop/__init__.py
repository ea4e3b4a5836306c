"""The paper's tabletop task: a Kuka iiwa, three cubes and two open boxes, 24 evaluation goals.

Importing the package registers ``poel/Tabletop-v0`` with Gymnasium, so
``gym.make("poel_task_tabletop:poel/Tabletop-v0", sim="pybullet")`` works
in a fresh process. The ``tabletop`` task record (:mod:`.plugin`) is what
the kernel and the trainer see.
"""

from __future__ import annotations

from .env import ENV_ID, TabletopEnv, register
from .goals import Goal, get_goal, goal_suite
from .scene import DEFAULT_SCENE, Scene
from .task import TabletopTask

__all__ = ["DEFAULT_SCENE", "ENV_ID", "Goal", "Scene", "TabletopEnv", "TabletopTask", "get_goal", "goal_suite",
           "register"]

register()
