"""The Gymnasium environment ``poel/Tabletop-v0`` over any simulator backend.

Action (5,) in [-1, 1]: deltas of the 4 free arm joints (scaled by
``RobotSpec.max_delta`` rad) and the gripper command (-1 open ... +1 closed).
Observations: ``obs_mode="pixels"`` gives ``{"image": (64, 64, 3) uint8,
"proprio": (8,)}``; ``obs_mode="state"`` gives ``{"proprio": (8,),
"objects": (3, 7)}`` (cube position + quaternion). ``proprio`` is the 4 free
joints, the gripper closure and the end-effector position. The reward is 0:
POEL's rewards are intrinsic and computed by the agent from ``info``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from poel_core.errors import ConfigError
from poel_core.simulator import Simulator
from poel_core.state import SimState

from . import kinematics, success
from . import thresholds as T
from .scene import DEFAULT_SCENE, Scene

OBS_MODES = ("pixels", "state")
INIT_MODES = ("home", "near", "state")


class TabletopEnv(gym.Env):
    """The paper's testbed as a Gymnasium environment."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        sim: str | Simulator = "pybullet",
        obs_mode: str = "pixels",
        render_mode: str | None = None,
        episode_length: int | None = None,
        scene: Scene = DEFAULT_SCENE,
        sim_options: dict[str, Any] | None = None,
    ) -> None:
        if obs_mode not in OBS_MODES:
            raise ConfigError(f"unknown obs_mode {obs_mode!r}", f"choose one of: {', '.join(OBS_MODES)}")
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"unsupported render_mode {render_mode!r}", "use render_mode='rgb_array'")
        self.scene = scene
        self.obs_mode = obs_mode
        self.render_mode = render_mode
        self.episode_length = episode_length or scene.episode_length
        if isinstance(sim, str):
            from poel_core.registry import create

            self.sim_name = sim
            self.sim: Simulator = create("simulator", sim, scene=scene, **(sim_options or {}))
        else:
            self.sim_name = type(sim).__name__
            self.sim = sim
        robot = scene.robot
        self._free = list(robot.free_joints)
        self._lo = np.array([lim[0] for lim in robot.joint_limits])
        self._hi = np.array([lim[1] for lim in robot.joint_limits])
        self.action_space = gym.spaces.Box(-1.0, 1.0, (len(self._free) + 1,), np.float32)
        proprio = gym.spaces.Box(-np.inf, np.inf, (len(self._free) + 4,), np.float32)
        if obs_mode == "pixels":
            cam = scene.camera
            self.observation_space = gym.spaces.Dict(
                {"image": gym.spaces.Box(0, 255, (cam.height, cam.width, 3), np.uint8), "proprio": proprio}
            )
        else:
            self.observation_space = gym.spaces.Dict(
                {"proprio": proprio, "objects": gym.spaces.Box(-np.inf, np.inf, (len(scene.cubes), 7), np.float32)}
            )
        self._t = 0
        self._target = np.array(robot.home, dtype=float)
        self._gripper = 0.0
        self._initial_heights: dict[str, float] = {}

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        init = options.pop("init", "home")
        if init not in INIT_MODES:
            raise ConfigError(f"unknown reset init {init!r}", f"choose one of: {', '.join(INIT_MODES)}")
        self.sim.reset(seed=seed)
        state = self.sim.get_state()
        if init == "near":
            state.joints = self._near_joints(options.pop("object", None), state)
            self.sim.set_state(state)
        elif init == "state":
            given = options.pop("state")
            state = given if isinstance(given, SimState) else SimState.from_dict(given)
            self.sim.set_state(state)
        if options:
            raise ConfigError(f"unknown reset options {sorted(options)}", "use init, object, state")
        state = self.sim.get_state()
        self._target = np.array(state.joints, dtype=float)
        self._gripper = float(state.gripper)
        self.sim.control(self._target, self._gripper)
        self._initial_heights = {c.name: float(state.position(c.name)[2]) for c in self.scene.cubes}
        self._t = 0
        return self._observe(state), self._info(state)

    def step(self, action: np.ndarray):
        a = np.clip(np.asarray(action, dtype=float).reshape(-1), -1.0, 1.0)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        measured = np.asarray(self.sim.get_state().joints, dtype=float)
        # integrate on the commanded target, kept within reach of the measured joints
        base = np.clip(self._target, measured - 0.3, measured + 0.3)
        target = base.copy()
        target[self._free] = base[self._free] + a[:-1] * self.scene.robot.max_delta
        target[list(self.scene.robot.fixed_joints)] = self.scene.robot.fixed_value
        self._target = np.clip(target, self._lo, self._hi)
        self._gripper = float((a[-1] + 1.0) / 2.0)
        self.sim.control(self._target, self._gripper)
        self.sim.step(self.scene.substeps)
        self._put_back_fallen()
        self._t += 1
        state = self.sim.get_state()
        truncated = self._t >= self.episode_length
        return self._observe(state), 0.0, False, truncated, self._info(state)

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        return self.sim.render().rgb

    def close(self) -> None:
        self.sim.close()

    # ------------------------------------------------------------------ helpers
    @property
    def initial_heights(self) -> dict[str, float]:
        """Cube heights at the start of the episode (for the lifting label)."""
        return dict(self._initial_heights)

    def _near_joints(self, obj: str | None, state: SimState) -> np.ndarray:
        """Joints putting the end effector within ``NEAR_START_RADIUS`` of ``obj`` (random if None)."""
        names = [c.name for c in self.scene.cubes]
        if obj is None:
            obj = names[int(self.np_random.integers(len(names)))]
        if obj not in names:
            raise ConfigError(f"unknown object {obj!r} for a near start", f"choose one of: {', '.join(names)}")
        centre = state.position(obj)
        for _ in range(20):
            d = self.np_random.normal(size=3)
            d[2] = abs(d[2]) + 0.5  # above the object, never into the table
            d = d / np.linalg.norm(d) * self.np_random.uniform(0.04, T.NEAR_START_RADIUS * 0.95)
            point = centre + d
            point[2] = max(point[2], centre[2] + 0.045)
            if np.linalg.norm(point - centre) > T.NEAR_START_RADIUS:
                continue
            try:
                return kinematics.inverse(point, self.scene.robot)
            except ValueError:
                continue
        return kinematics.inverse(centre + np.array([0.0, 0.0, 0.06]), self.scene.robot)

    def _put_back_fallen(self) -> None:
        hx, hy = self.scene.table_half_extents
        state = self.sim.get_state()
        for cube in self.scene.cubes:
            p = state.position(cube.name)
            off = abs(p[0]) > hx + T.OFF_TABLE_MARGIN or abs(p[1]) > hy + T.OFF_TABLE_MARGIN
            if off or p[2] < -T.OFF_TABLE_DROP:
                yaw = cube.yaw
                self.sim.set_object_pose(cube.name, cube.position, (0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)))

    def _proprio(self, state: SimState) -> np.ndarray:
        return np.concatenate(
            [np.asarray(state.joints)[self._free], [state.gripper], state.ee_position]
        ).astype(np.float32)  # (8,)

    def _observe(self, state: SimState) -> dict[str, np.ndarray]:
        if self.obs_mode == "pixels":
            return {"image": self.sim.render().rgb, "proprio": self._proprio(state)}
        objects = np.stack(
            [np.concatenate([state.objects[c.name].position, state.objects[c.name].quat]) for c in self.scene.cubes]
        ).astype(np.float32)  # (3, 7)
        return {"proprio": self._proprio(state), "objects": objects}

    def _info(self, state: SimState) -> dict[str, Any]:
        return {
            "state": state.to_dict(),
            "ee_position": np.array(state.ee_position, dtype=np.float32),
            "object_positions": {k: np.array(v.position, dtype=np.float32) for k, v in state.objects.items()},
            "labels": success.labels(state, self._initial_heights),
            "t": self._t,
        }


ENV_ID = "poel/Tabletop-v0"


def register() -> None:
    """Register ``poel/Tabletop-v0`` with Gymnasium (idempotent).

    ``max_episode_steps`` is the scene's episode length, so ``env.spec`` tells
    wrappers and libraries how long an episode is; ``gymnasium.make`` then adds
    its ``TimeLimit``, which truncates on the same step as the env itself. For
    other lengths pass both: ``episode_length=N, max_episode_steps=N``.
    """
    if ENV_ID not in gym.registry:
        gym.register(ENV_ID, entry_point="poel_task_tabletop.env:TabletopEnv",
                     max_episode_steps=DEFAULT_SCENE.episode_length)
