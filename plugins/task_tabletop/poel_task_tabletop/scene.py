"""The paper's tabletop scene, defined once as data.

Every simulator plugin builds exactly this scene, so goals, success tests
and labels mean the same thing on every backend. World frame: z up, the
table top at z = 0, the robot base at the origin facing +x, lengths in
metres, angles in radians, quaternions (x, y, z, w).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from poel_core.records import SceneObject


@dataclass(frozen=True)
class CubeSpec:
    """A free cube resting on the table (centre position, yaw about z)."""

    name: str
    colour: str
    rgba: tuple[float, float, float, float]
    position: tuple[float, float, float]
    size: float = 0.05
    mass: float = 0.1

    @property
    def yaw(self) -> float:
        """Cubes face the robot, so a top-down grasp needs no wrist rotation."""
        return math.atan2(self.position[1], self.position[0])

    def as_scene_object(self) -> SceneObject:
        return SceneObject(self.name, self.colour, "cube", (self.size,) * 3)


@dataclass(frozen=True)
class BoxSpec:
    """An open, static box (a tray): floor plus four walls."""

    name: str
    colour: str
    rgba: tuple[float, float, float, float]
    position: tuple[float, float, float]  # centre of the floor, on the table
    inner: tuple[float, float] = (0.14, 0.14)  # inner x, y extents
    wall_height: float = 0.05
    wall_thickness: float = 0.01

    def as_scene_object(self) -> SceneObject:
        t = 2 * self.wall_thickness
        return SceneObject(
            self.name, self.colour, "box", (self.inner[0] + t, self.inner[1] + t, self.wall_height)
        )


@dataclass(frozen=True)
class CameraSpec:
    """The fixed camera: eye, look-at target, vertical field of view, image size."""

    eye: tuple[float, float, float] = (1.15, 0.0, 0.80)
    target: tuple[float, float, float] = (0.45, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fovy_deg: float = 50.0
    width: int = 64
    height: int = 64
    near: float = 0.05
    far: float = 3.0


@dataclass(frozen=True)
class RobotSpec:
    """The Kuka LBR iiwa 7 with a parallel gripper, and its 5-DoF action.

    The agent moves four arm joints by position deltas and opens/closes the
    gripper; the other three joints stay at ``fixed_value``.
    """

    joint_count: int = 7
    free_joints: tuple[int, ...] = (0, 1, 3, 5)
    fixed_joints: tuple[int, ...] = (2, 4, 6)
    fixed_value: float = 0.0
    joint_limits: tuple[tuple[float, float], ...] = (
        (-2.967, 2.967),
        (-2.094, 2.094),
        (-2.967, 2.967),
        (-2.094, 2.094),
        (-2.967, 2.967),
        (-2.094, 2.094),
        (-3.054, 3.054),
    )
    # home: gripper above the table centre, pointing down (joint 5 = -(j1 + j3) + pi/2 ... see kinematics)
    home: tuple[float, ...] = (0.0, 0.45, 0.0, -1.55, 0.0, 1.14, 0.0)
    max_delta: float = 0.1  # rad per step at |action| = 1
    gripper_open: float = 0.0  # gripper command in [0, 1]: 0 open, 1 closed


@dataclass(frozen=True)
class Scene:
    """Everything a simulator needs to build the paper's testbed."""

    table_half_extents: tuple[float, float] = (0.9, 0.7)
    table_height: float = 0.0
    robot: RobotSpec = field(default_factory=RobotSpec)
    cubes: tuple[CubeSpec, ...] = (
        CubeSpec("red_cube", "red", (0.85, 0.1, 0.1, 1.0), (0.68, 0.0, 0.025)),
        CubeSpec("green_cube", "green", (0.1, 0.75, 0.15, 1.0), (0.50, 0.15, 0.025)),
        CubeSpec("blue_cube", "blue", (0.1, 0.2, 0.85, 1.0), (0.50, -0.15, 0.025)),
    )
    boxes: tuple[BoxSpec, ...] = (
        BoxSpec("left_box", "brown", (0.55, 0.4, 0.25, 1.0), (0.32, 0.40, 0.0)),
        BoxSpec("right_box", "grey", (0.5, 0.5, 0.5, 1.0), (0.32, -0.40, 0.0)),
    )
    camera: CameraSpec = field(default_factory=CameraSpec)
    episode_length: int = 150
    control_hz: float = 10.0  # agent steps per simulated second
    physics_hz: float = 240.0

    @property
    def objects(self) -> tuple[SceneObject, ...]:
        """Every detectable object, cubes then boxes."""
        return tuple(c.as_scene_object() for c in self.cubes) + tuple(
            b.as_scene_object() for b in self.boxes
        )

    def cube(self, name: str) -> CubeSpec:
        for cube in self.cubes:
            if cube.name == name:
                return cube
        raise KeyError(f"no cube {name!r} in the scene; cubes: {[c.name for c in self.cubes]}")

    def box(self, name: str) -> BoxSpec:
        for box in self.boxes:
            if box.name == name:
                return box
        raise KeyError(f"no box {name!r} in the scene; boxes: {[b.name for b in self.boxes]}")

    @property
    def substeps(self) -> int:
        """Physics steps per agent step."""
        return round(self.physics_hz / self.control_hz)


DEFAULT_SCENE = Scene()
