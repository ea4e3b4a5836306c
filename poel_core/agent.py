"""What an agent plugin offers to the run loop (a structural protocol): actions, and updates from replay.

``factory(spec=EnvSpec, config=dict, device=str, seed=int)``; a method reaches the agent as a
:class:`MethodChoice` through its record's ``method(config, choice)``: nobody else edits its config.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

#: Episode modes: the explorer collects data; the achiever pursues a replay goal, or an evaluation goal.
MODES = ("explore", "achieve", "eval")


@dataclass(frozen=True)
class MethodChoice:
    """What a method asks of an agent: ``rewards`` (reward name -> weight) and ``start`` (applied by the run loop)."""

    name: str
    rewards: Mapping[str, float]
    start: str


@dataclass(frozen=True)
class EnvSpec:
    """The shapes an agent is built for: ``observation`` key -> (shape, dtype), e.g. ``((3, 7), "float32")``."""

    obs_mode: str
    observation: Mapping[str, tuple[tuple[int, ...], str]]
    action_dim: int
    episode_length: int
    object_names: tuple[str, ...] = ()

    @classmethod
    def from_env(cls, env: Any) -> EnvSpec:
        """Read the spec off a task's environment (e.g. :class:`poel_task_tabletop.env.TabletopEnv`)."""
        obs = {k: (tuple(int(d) for d in s.shape), np.dtype(s.dtype).name) for k, s in env.observation_space.items()}
        return cls(obs_mode=env.obs_mode, observation=obs, action_dim=int(env.action_space.shape[0]),
                   episode_length=int(env.episode_length), object_names=tuple(c.name for c in env.scene.cubes))

    def to_dict(self) -> dict[str, Any]:
        return {"obs_mode": self.obs_mode, "observation": {k: [list(s), d] for k, (s, d) in self.observation.items()},
                "action_dim": self.action_dim, "episode_length": self.episode_length,
                "object_names": list(self.object_names)}


@dataclass
class EpisodePlan:
    """What the next training episode is for: ``mode`` and, for ``achieve``, the goal observation."""

    mode: str = "explore"
    goal: Mapping[str, np.ndarray] | None = None
    info: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class Agent(Protocol):
    """A learning agent: observations without a batch axis, ``state`` its recurrent state (None at a start).

    :meth:`state_dict` holds numpy arrays and JSON values, so a checkpoint never pickles code.
    """

    def plan_episode(self, episode: int, replay: Any, rng: np.random.Generator) -> EpisodePlan:
        """Choose explorer or achiever for training episode ``episode`` (goals come from ``replay``)."""

    def act(
        self, obs: Mapping[str, np.ndarray], state: Any, mode: str, goal: Mapping[str, np.ndarray] | None = None
    ) -> tuple[np.ndarray, Any]:
        """One action (action_dim,) in [-1, 1] and the next recurrent state."""

    def update(self, replay: Any, context: Any) -> dict[str, float]:
        """One gradient update from replay; returns scalar metrics (losses must be finite)."""

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: Mapping[str, Any]) -> None: ...
