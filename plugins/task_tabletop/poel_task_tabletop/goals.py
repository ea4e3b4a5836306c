"""The paper's 24 evaluation goals, defined once as data.

Each goal is a target state (arm joints, gripper, object positions) from
which simulators render the goal image, plus the success test that scores
an episode against it. Arm targets given as end-effector points are turned
into joints by the task's inverse kinematics, so every backend receives the
same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from poel_core.state import ObjectPose, SimState

from . import kinematics, success
from . import thresholds as T
from .scene import DEFAULT_SCENE, Scene

CATEGORIES = ("posture", "reaching", "pushing", "pick_place")


@dataclass(frozen=True)
class Goal:
    """One evaluation goal.

    ``joints`` (7,) is the arm posture of the goal image; ``objects`` maps the
    objects the goal moves to their target positions (others stay at their
    scene positions); ``box`` and ``target_xy`` parametrise the success test.
    """

    name: str
    category: str
    joints: tuple[float, ...]
    object: str | None = None
    objects: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    target_xy: tuple[float, float] | None = None
    box: str | None = None
    gripper: float = 0.0
    description: str = ""

    def target_state(self, scene: Scene = DEFAULT_SCENE) -> SimState:
        """The full ground-truth state the goal image shows."""
        objects = {}
        for cube in scene.cubes:
            pos = self.objects.get(cube.name, cube.position)
            yaw = cube.yaw
            objects[cube.name] = ObjectPose(
                np.array(pos, dtype=float), np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])
            )
        joints = np.array(self.joints, dtype=float)
        return SimState(joints, self.gripper, kinematics.forward(joints)[0], objects)

    def success(self, state: SimState, scene: Scene = DEFAULT_SCENE) -> bool:
        """Whether ``state`` achieves this goal."""
        if self.category == "posture":
            return success.posture_success(state, np.array(self.joints), scene)
        if self.category == "reaching":
            return success.reach_success(state, self.object)
        if self.category == "pushing":
            return success.push_success(state, self.object, np.array(self.target_xy))
        if self.category == "pick_place":
            return success.place_success(state, self.object, self.box, scene)
        raise ValueError(f"unknown goal category {self.category!r}")

    def distance(self, state: SimState, scene: Scene = DEFAULT_SCENE) -> float:
        """How far ``state`` is from achieving this goal, in the quantity its success test thresholds.

        Success is binary and one goal is close to one outcome per evaluation, so two methods
        that both fail (or both succeed) look the same; the distance tells by how much. Posture:
        the largest free-joint error (rad); reaching: end effector to cube centre (m); pushing:
        cube to target in the table plane (m); pick-and-place: cube to the box's centre in the
        table plane (m).
        """
        if self.category == "posture":
            return self.arm_distance(state, scene)
        if self.category == "reaching":
            return float(np.linalg.norm(state.ee_position - state.position(self.object)))
        if self.category == "pushing":
            return float(np.linalg.norm(state.position(self.object)[:2] - np.asarray(self.target_xy)))
        if self.category == "pick_place":
            return float(np.linalg.norm(state.position(self.object)[:2] - np.asarray(scene.box(self.box).position)[:2]))
        raise ValueError(f"unknown goal category {self.category!r}")

    def arm_distance(self, state: SimState, scene: Scene = DEFAULT_SCENE) -> float:
        """The largest free-joint error (rad) from the arm of the goal image, whatever the category.

        Every goal image shows an arm posture too (behind the pushed cube, above the box), and the
        achiever is rewarded for matching the whole image: an arm at the goal's posture with the
        cube where it was is the achiever matching the arm and not moving the object.
        """
        return success.posture_error(state, np.array(self.joints), scene)


def _ik(point: tuple[float, float, float], scene: Scene) -> tuple[float, ...]:
    return tuple(float(x) for x in kinematics.inverse(np.array(point), scene.robot))


def _postures(scene: Scene) -> list[Goal]:
    home = np.array(scene.robot.home)
    variants = {
        "home": home,
        "left": home + np.array([0.9, 0, 0, 0, 0, 0, 0]),
        "right": home + np.array([-0.9, 0, 0, 0, 0, 0, 0]),
        "raised": np.array([0.0, 0.0, 0.0, -1.2, 0.0, 0.6, 0.0]),
        "forward": np.array([0.0, 0.95, 0.0, -0.9, 0.0, 0.9, 0.0]),
        "twisted": np.array([0.6, 0.25, 0.0, -1.9, 0.0, -0.4, 0.0]),
    }
    return [
        Goal(f"posture_{k}", "posture", tuple(float(x) for x in q), description=f"arm in the {k} posture")
        for k, q in variants.items()
    ]


def _push_targets(scene: Scene, cube: str) -> list[tuple[float, float]]:
    x, y, _ = scene.cube(cube).position
    side = np.sign(y) or 1.0
    # the last target keeps the cube's footprint 3 cm clear of the nearer box's wall (x <= 0.40)
    return [(x + 0.22, y), (x, y + 0.23 * side), (x + 0.18, y + 0.18 * side), (x - 0.06, y + 0.22 * side)]


def _pushes(scene: Scene, cube: str) -> list[Goal]:
    spec = scene.cube(cube)
    goals = []
    for i, (tx, ty) in enumerate(_push_targets(scene, cube)):
        start = np.array(spec.position[:2])
        direction = (np.array([tx, ty]) - start) / np.linalg.norm(np.array([tx, ty]) - start)
        behind = np.array([tx, ty]) - direction * 0.08  # gripper just behind the pushed cube
        arm = _ik((float(behind[0]), float(behind[1]), 0.03 + kinematics.EE_CLEARANCE), scene)
        goals.append(
            Goal(
                f"push_{cube.split('_')[0]}_{i}",
                "pushing",
                arm,
                object=cube,
                objects={cube: (tx, ty, spec.position[2])},
                target_xy=(tx, ty),
                description=f"push the {spec.colour} cube to ({tx:.2f}, {ty:.2f})",
            )
        )
    return goals


def _placements(scene: Scene, cube: str) -> list[Goal]:
    spec = scene.cube(cube)
    goals = []
    for box in scene.boxes:
        bx, by, bz = box.position
        for variant in ("over", "home"):
            arm = _ik((bx, by, bz + 0.20), scene) if variant == "over" else scene.robot.home
            goals.append(
                Goal(
                    f"place_{cube.split('_')[0]}_{box.name}_{variant}",
                    "pick_place",
                    tuple(float(x) for x in arm),
                    object=cube,
                    objects={cube: (bx, by, bz + box.wall_thickness + spec.size / 2)},
                    box=box.name,
                    description=f"put the {spec.colour} cube in the {box.name.replace('_', ' ')}"
                    + (" (arm above it)" if variant == "over" else " (arm at home)"),
                )
            )
    return goals


def _reaches(scene: Scene) -> list[Goal]:
    goals = []
    for cube in ("blue_cube", "green_cube"):
        x, y, z = scene.cube(cube).position
        arm = _ik((x, y, z + 0.06), scene)
        goals.append(Goal(f"reach_{cube.split('_')[0]}", "reaching", arm, object=cube,
                          description=f"end effector at the {cube.split('_')[0]} cube"))
    return goals


@lru_cache(maxsize=4)
def goal_suite(scene: Scene = DEFAULT_SCENE) -> tuple[Goal, ...]:
    """The 24 goals: 6 posture, 2 reaching, 8 pushing, 8 pick-and-place."""
    goals = _postures(scene) + _reaches(scene)
    goals += _pushes(scene, "green_cube") + _pushes(scene, "blue_cube")
    goals += _placements(scene, "green_cube") + _placements(scene, "blue_cube")
    for g in goals:
        if g.category == "pushing":
            start = np.array(scene.cube(g.object).position[:2])
            assert np.linalg.norm(start - np.array(g.target_xy)) >= T.PUSH_MIN_DISPLACEMENT, g.name
    return tuple(goals)


def get_goal(name: str, scene: Scene = DEFAULT_SCENE) -> Goal:
    """Look a goal up by name; an unknown name lists the valid ones."""
    from poel_core.errors import ConfigError

    for g in goal_suite(scene):
        if g.name == name:
            return g
    raise ConfigError(f"unknown goal {name!r}", "see 'poel goals list' for the 24 names")
