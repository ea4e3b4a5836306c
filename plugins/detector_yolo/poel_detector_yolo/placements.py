"""Random scenes for detector data, made only through the Simulator protocol.

Each sample teleports the arm and the cubes with ``set_state`` (no physics
steps: a floating cube is a cube being carried or dropped), choosing for
every cube one of the situations the agent meets: resting on the table,
inside a box, lifted, stacked, tumbled, or held in the gripper.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from poel_task_tabletop import kinematics
from poel_task_tabletop.scene import Scene

from poel_core.records import CameraParams
from poel_core.state import ObjectPose, SimState

#: Table area the objects are drawn from (m), before the visibility test.
XY_RANGE = ((0.2, 0.9), (-0.55, 0.55))
#: Gripper targets for arm poses (m).
EE_RANGE = ((0.3, 0.75), (-0.35, 0.35), (0.04, 0.45))


@dataclass(frozen=True)
class Mix:
    """Probabilities of each cube situation (normalised) and of the arm holding a cube."""

    table: float = 0.5
    box: float = 0.2
    lifted: float = 0.15
    stacked: float = 0.05
    tumbled: float = 0.1
    held: float = 0.3  # probability, per image, that one cube is in the gripper


def yaw_quat(yaw: float) -> np.ndarray:
    return np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])


def random_quat(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def visible(camera: CameraParams, point: np.ndarray, margin: float = 2.0) -> bool:
    u, v, z = camera.project(np.asarray(point)[None])[0]
    return z > 0 and margin <= u <= camera.width - margin and margin <= v <= camera.height - margin


class Sampler:
    """Draws random :class:`SimState` s for one scene and camera."""

    def __init__(self, scene: Scene, camera: CameraParams, mix: Mix = Mix()) -> None:
        self.scene, self.camera, self.mix = scene, camera, mix
        names = ("table", "box", "lifted", "stacked", "tumbled")
        p = np.array([getattr(mix, n) for n in names], dtype=float)
        self.situations, self.p = names, p / p.sum()

    # ------------------------------------------------------------------ arm
    def arm(self, rng: np.random.Generator, target: np.ndarray | None = None) -> np.ndarray:
        """Joint angles (7,): home, or the gripper pointed down at a random (or given) point, plus noise."""
        robot = self.scene.robot
        q = np.array(robot.home, dtype=float)
        if target is not None or rng.random() < 0.75:
            goal = target if target is not None else np.array([rng.uniform(*r) for r in EE_RANGE])
            try:
                q = kinematics.inverse(goal, robot)
            except ValueError:
                q = np.array(robot.home, dtype=float)
        if target is None:
            free = list(robot.free_joints)
            q[free] += rng.normal(0, 0.12, len(free))
        lo = np.array([lim[0] for lim in robot.joint_limits])
        hi = np.array([lim[1] for lim in robot.joint_limits])
        return np.clip(q, lo, hi)

    # ------------------------------------------------------------------ cubes
    def _box_free(self, xy: np.ndarray, half: float) -> bool:
        """True if a cube of half-size ``half`` at ``xy`` clears every box's walls."""
        for b in self.scene.boxes:
            ext = np.array(b.inner) / 2 + b.wall_thickness + half + 0.005
            if np.all(np.abs(xy - np.array(b.position[:2])) < ext):
                return False
        return True

    def _on_table(self, rng: np.random.Generator, half: float) -> np.ndarray:
        for _ in range(200):
            xy = np.array([rng.uniform(*XY_RANGE[0]), rng.uniform(*XY_RANGE[1])])
            p = np.array([xy[0], xy[1], self.scene.table_height + half])
            if self._box_free(xy, half) and visible(self.camera, p, 3.0):
                return p
        return np.array([0.5, 0.0, self.scene.table_height + half])

    def _in_box(self, rng: np.random.Generator, half: float) -> np.ndarray:
        b = self.scene.boxes[rng.integers(len(self.scene.boxes))]
        room = np.array(b.inner) / 2 - half - 0.004
        xy = np.array(b.position[:2]) + rng.uniform(-room, room)
        return np.array([xy[0], xy[1], b.position[2] + b.wall_thickness + half])

    def cube_pose(
        self, situation: str, rng: np.random.Generator, half: float, supports: list[np.ndarray]
    ) -> ObjectPose:
        """A pose for one cube in ``situation``; ``supports`` are resting cubes it may be stacked on."""
        if situation == "box":
            p = self._in_box(rng, half)
        elif situation == "stacked":
            below = supports[rng.integers(len(supports))]
            p = below + np.array([*rng.normal(0, 0.008, 2), 2 * half])
        else:
            p = self._on_table(rng, half)
            if situation == "lifted":
                p[2] += rng.uniform(0.03, 0.3)
            elif situation == "tumbled":
                p[2] += rng.uniform(0.0, 0.15)
            while p[2] > self.scene.table_height + half + 0.01 and not visible(self.camera, p, 3.0):
                p[2] = self.scene.table_height + half + 0.5 * (p[2] - self.scene.table_height - half)
        p[2] = max(p[2], self.scene.table_height + half)
        # cubes face the robot (the scene's convention) give or take 45 degrees
        quat = random_quat(rng) if situation == "tumbled" else yaw_quat(
            np.arctan2(p[1], p[0]) + rng.uniform(-np.pi / 4, np.pi / 4)
        )
        return ObjectPose(p, quat)

    def _clear(self, p: np.ndarray, placed: list[np.ndarray], half: float) -> bool:
        return all(np.linalg.norm(p - q) > 2.3 * half for q in placed)

    # ------------------------------------------------------------------ scene
    def sample(self, base: SimState, rng: np.random.Generator) -> tuple[SimState, dict[str, str]]:
        """A new state from ``base`` and what happened to each cube (name -> situation)."""
        state = base.copy()
        cubes = list(self.scene.cubes)
        situations: dict[str, str] = {}
        placed: list[np.ndarray] = []
        supports: list[np.ndarray] = []
        held = cubes[rng.integers(len(cubes))].name if rng.random() < self.mix.held else None
        if held is not None:
            target = np.array([rng.uniform(0.35, 0.72), rng.uniform(-0.3, 0.3), rng.uniform(0.04, 0.35)])
            state.joints = self.arm(rng, target)
            ee, R = kinematics.forward(state.joints)
            yaw = float(np.arctan2(R[1, 0], R[0, 0]))
            state.objects[held] = ObjectPose(ee.copy(), yaw_quat(yaw))
            state.gripper = float(rng.uniform(0.5, 0.8))
            situations[held] = "held"
            placed.append(ee.copy())
        else:
            state.joints = self.arm(rng)
            state.gripper = float(rng.choice([0.0, rng.uniform(0, 1)]))
        for cube in cubes:
            if cube.name == held:
                continue
            half = cube.size / 2
            for _ in range(50):
                situation = str(rng.choice(self.situations, p=self.p))
                if situation == "stacked" and not supports:
                    continue
                pose = self.cube_pose(situation, rng, half, supports)
                if self._clear(pose.position, placed, half * (0.8 if situation == "stacked" else 1.0)):
                    break
            state.objects[cube.name] = pose
            situations[cube.name] = situation
            placed.append(pose.position)
            if situation in ("table", "box"):
                supports.append(pose.position)
        state.ee_position = kinematics.forward(state.joints)[0]
        return state, situations
