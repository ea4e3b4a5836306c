"""Build the core's :class:`Scene` in a PyBullet client: table, robot, cubes, boxes.

Every body is created from the scene data; nothing here chooses positions.
The returned ids are what the simulator keeps to read and write state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pybullet_data
from poel_task_tabletop.scene import BoxSpec, CubeSpec, Scene

from ._pybullet import p

ROBOT_SDF = "kuka_iiwa/kuka_with_gripper2.sdf"
TABLE_THICKNESS = 0.05
TABLE_RGBA = (0.72, 0.6, 0.45, 1.0)
# friction of cubes, table and box floors; the fingertips have 0.8 from the SDF
CUBE_FRICTION = 0.8
TABLE_FRICTION = 0.6


@dataclass
class SceneBodies:
    """PyBullet body ids of one built scene (cubes and boxes in scene order)."""

    table: int
    robot: int
    cubes: dict[str, int]
    boxes: dict[str, int]


def yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of a rotation about z."""
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def build_scene(scene: Scene, client: int, robot_sdf: str = ROBOT_SDF) -> SceneBodies:
    """Create every body of ``scene`` in ``client``; the robot is left at joint angles zero."""
    p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    table = _table(scene, client)
    robot = _robot(client, robot_sdf)
    cubes = {c.name: _cube(c, client) for c in scene.cubes}
    boxes = {b.name: _box(b, client) for b in scene.boxes}
    return SceneBodies(table, robot, cubes, boxes)


def _table(scene: Scene, client: int) -> int:
    hx, hy = scene.table_half_extents
    half = (hx, hy, TABLE_THICKNESS / 2)
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=TABLE_RGBA, physicsClientId=client)
    body = p.createMultiBody(0.0, col, vis, (0.0, 0.0, scene.table_height - TABLE_THICKNESS / 2),
                             physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=TABLE_FRICTION, physicsClientId=client)
    return body


def _robot(client: int, sdf: str) -> int:
    """The iiwa with its two-finger gripper; its link-0 frame is put at the world origin.

    PyBullet places a base by its centre of mass, so the base's inertial
    offset is added to reach the link frame the core's kinematics uses.
    """
    robot = p.loadSDF(sdf, physicsClientId=client)[0]
    inertial = p.getDynamicsInfo(robot, -1, physicsClientId=client)[3]
    p.resetBasePositionAndOrientation(robot, inertial, (0.0, 0.0, 0.0, 1.0), physicsClientId=client)
    return robot


def _cube(cube: CubeSpec, client: int) -> int:
    half = (cube.size / 2,) * 3
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=cube.rgba, physicsClientId=client)
    body = p.createMultiBody(cube.mass, col, vis, cube.position, yaw_quat(cube.yaw), physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=CUBE_FRICTION, spinningFriction=0.001, rollingFriction=0.0,
                     physicsClientId=client)
    return body


def _box(box: BoxSpec, client: int) -> int:
    """An open tray: a floor of ``wall_thickness`` and four walls standing on the table."""
    ix, iy = box.inner
    t, h = box.wall_thickness, box.wall_height
    ox, oy = ix / 2 + t, iy / 2 + t  # outer half extents
    parts = [
        ((ox, oy, t / 2), (0.0, 0.0, t / 2)),  # floor
        ((t / 2, oy, h / 2), (ix / 2 + t / 2, 0.0, h / 2)),  # +x wall
        ((t / 2, oy, h / 2), (-ix / 2 - t / 2, 0.0, h / 2)),  # -x wall
        ((ix / 2, t / 2, h / 2), (0.0, iy / 2 + t / 2, h / 2)),  # +y wall
        ((ix / 2, t / 2, h / 2), (0.0, -iy / 2 - t / 2, h / 2)),  # -y wall
    ]
    halves = [list(half) for half, _ in parts]
    offsets = [list(off) for _, off in parts]
    col = p.createCollisionShapeArray([p.GEOM_BOX] * len(parts), halfExtents=halves, collisionFramePositions=offsets,
                                      physicsClientId=client)
    vis = p.createVisualShapeArray([p.GEOM_BOX] * len(parts), halfExtents=halves, visualFramePositions=offsets,
                                   rgbaColors=[list(box.rgba)] * len(parts), physicsClientId=client)
    body = p.createMultiBody(0.0, col, vis, box.position, physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=TABLE_FRICTION, physicsClientId=client)
    return body
