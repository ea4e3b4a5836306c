"""The tabletop scene as MJCF, generated from the core's scene data.

Nothing here is read from a model file: the arm's bodies sit at the joint
origins of :data:`poel_task_tabletop.kinematics.JOINT_ORIGINS` with hinge axes along
local z and the limits of :class:`RobotSpec`, so MuJoCo's end effector is
the core's forward kinematics by construction. The parallel-jaw gripper is
sized so that the point between its fingertips lies ``EE_OFFSET`` along the
joint-7 z axis and ``EE_LATERAL`` along its y axis; both are read when the
model is built, so the two never drift apart.

Collision groups: scene geoms (table, boxes, cubes) have contype 1 and
conaffinity 1; robot geoms have contype 2 and conaffinity 1, so the robot
touches the scene but never itself.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from poel_task_tabletop import kinematics
from poel_task_tabletop.scene import BoxSpec, CubeSpec, Scene

from .camera import look_at_axes

#: Link masses (kg) of the iiwa 7, links 1..7, as in the URDF.
LINK_MASSES = (4.0, 4.0, 3.0, 2.7, 1.7, 1.8, 0.3)
#: Capsule radii (m) of links 1..7.
LINK_RADII = (0.065, 0.06, 0.06, 0.055, 0.055, 0.05, 0.04)
#: Torque limits (N m) of the iiwa 7 joints: the position actuators saturate here.
TORQUE_LIMITS = (320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0)
#: Position gains (N m / rad) and joint damping (N m s / rad): about 0.01 rad static error.
JOINT_KP = (3000.0, 3000.0, 2000.0, 2000.0, 1000.0, 600.0, 400.0)
JOINT_DAMPING = (150.0, 150.0, 80.0, 80.0, 30.0, 15.0, 8.0)
JOINT_ARMATURE = (0.5, 0.5, 0.3, 0.3, 0.15, 0.1, 0.05)
FLANGE = 0.045  # joint-7 origin -> tool flange along local z (m)


@dataclass(frozen=True)
class GripperSpec:
    """A parallel jaw: two pads sliding along the joint-7 x axis; lengths in metres.

    ``travel`` is each finger's stroke: at closure 0 the pads stand
    ``2 * travel`` apart, at closure 1 they meet on the tool axis. The jaw
    closes along local x like the PyBullet model's fingers, so both grasp a
    cube across the same pair of faces.
    """

    travel: float = 0.045
    pad_half: tuple[float, float, float] = (0.006, 0.012, 0.035)  # x (thickness), y, z
    tip_below_ee: float = 0.015  # pad bottom below the end-effector point
    palm_half: tuple[float, float, float] = (0.07, 0.03, 0.01)
    kp: float = 300.0  # N/m: a 5 cm cube is squeezed with about 6 N per finger
    force_limit: float = 15.0
    damping: float = 4.0
    finger_mass: float = 0.05
    hand_mass: float = 0.5
    friction: float = 1.5


GRIPPER = GripperSpec()
TABLE_THICKNESS = 0.04
GROUND_Z = -0.7
TABLE_FRICTION = 0.5
CUBE_FRICTION = 0.5
MAX_RENDER_SIZE = 1024
#: No multisampling: a 64x64 RGB frame costs about 1.4 ms of CPU instead of 5 ms with
#: MuJoCo's default 4 samples, and edges are sampled like PyBullet's renderer samples them.
OFFSCREEN_SAMPLES = 0


def quat_wxyz_from_rpy(r: float, p: float, y: float) -> tuple[float, float, float, float]:
    """URDF roll-pitch-yaw (R = Rz(y) Ry(p) Rx(r)) as MuJoCo's (w, x, y, z) quaternion."""
    cr, sr = math.cos(r / 2), math.sin(r / 2)
    cp, sp = math.cos(p / 2), math.sin(p / 2)
    cy, sy = math.cos(y / 2), math.sin(y / 2)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def yaw_quat_wxyz(yaw: float) -> tuple[float, float, float, float]:
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


def _v(values: Iterable[float]) -> str:
    return " ".join(f"{float(x):.9g}" for x in values)


def _arm(scene: Scene, ee_offset: float, ee_lateral: float) -> str:
    """Nested bodies link1..link7 with the gripper; returns the XML of link1 and below."""
    robot = scene.robot
    origins = kinematics.JOINT_ORIGINS
    opened, closed = [], []
    for i, (xyz, rpy) in enumerate(origins):
        nxt = origins[i + 1][0] if i + 1 < len(origins) else (0.0, 0.0, FLANGE)
        lo, hi = robot.joint_limits[i]
        opened.append(
            f'<body name="link{i + 1}" pos="{_v(xyz)}" quat="{_v(quat_wxyz_from_rpy(*rpy))}" gravcomp="1">'
            f'<joint name="joint{i + 1}" class="arm" axis="0 0 1" range="{lo:.9g} {hi:.9g}" '
            f'damping="{JOINT_DAMPING[i]}" armature="{JOINT_ARMATURE[i]}"/>'
            f'<geom name="link{i + 1}" class="arm" type="capsule" fromto="0 0 0 {_v(nxt)}" '
            f'size="{LINK_RADII[i]}" mass="{LINK_MASSES[i]}"/>'
        )
        closed.append("</body>")
    return "\n".join(opened) + "\n" + _gripper(ee_offset, ee_lateral) + "\n" + "".join(closed)


def _gripper(ee: float, lateral: float, g: GripperSpec = GRIPPER) -> str:
    """Palm, wrist spacer, the two sliding pads and the end-effector site (children of link7).

    The end-effector point, the palm and the pads sit ``lateral`` along local
    y, where the core's kinematics puts the point between the fingertips.
    """
    pad_z = ee + g.tip_below_ee - g.pad_half[2]  # pad centre along the tool axis
    palm_z = pad_z - g.pad_half[2] - g.palm_half[2]
    parts = [f'<site name="ee" pos="0 {lateral:.9g} {ee:.9g}" size="0.005" group="4"/>']
    parts.append(
        f'<geom name="palm" class="arm" type="box" pos="0 {lateral:.9g} {palm_z:.9g}" size="{_v(g.palm_half)}" '
        f'mass="{g.hand_mass}" rgba="0.25 0.25 0.28 1"/>'
    )
    spacer_top = palm_z - g.palm_half[2]
    if spacer_top > FLANGE + 0.005:
        parts.append(
            f'<geom name="wrist" class="arm" type="cylinder" fromto="0 0 {FLANGE} 0 0 {spacer_top:.9g}" '
            f'size="0.035" mass="0.1" rgba="0.25 0.25 0.28 1"/>'
        )
    for side, sign in (("left", -1.0), ("right", 1.0)):
        x = sign * (g.travel + g.pad_half[0])
        parts.append(
            f'<body name="finger_{side}" pos="{x:.9g} {lateral:.9g} {pad_z:.9g}" gravcomp="1">'
            f'<joint name="finger_{side}" type="slide" axis="{-sign:g} 0 0" range="0 {g.travel}" '
            f'damping="{g.damping}" armature="0.01"/>'
            f'<geom name="finger_{side}" class="arm" type="box" size="{_v(g.pad_half)}" mass="{g.finger_mass}" '
            f'friction="{g.friction} 0.02 0.0001" condim="4" rgba="0.15 0.15 0.15 1"/>'
            "</body>"
        )
    return "\n".join(parts)


def _cube(cube: CubeSpec) -> str:
    h = cube.size / 2
    return (
        f'<body name="{cube.name}" pos="{_v(cube.position)}" quat="{_v(yaw_quat_wxyz(cube.yaw))}">'
        f'<freejoint name="{cube.name}"/>'
        f'<geom name="{cube.name}" class="scene" type="box" size="{h} {h} {h}" mass="{cube.mass}" '
        f'rgba="{_v(cube.rgba)}" friction="{CUBE_FRICTION} 0.005 0.0001"/>'
        "</body>"
    )


def box_geoms(box: BoxSpec) -> list[tuple[str, tuple[float, float, float], tuple[float, float, float]]]:
    """(name, centre offset from the box position, half sizes) of the floor and four walls."""
    t, h = box.wall_thickness, box.wall_height
    ix, iy = box.inner[0] / 2, box.inner[1] / 2
    return [
        ("floor", (0.0, 0.0, t / 2), (ix + t, iy + t, t / 2)),
        ("wall_px", (ix + t / 2, 0.0, h / 2), (t / 2, iy + t, h / 2)),
        ("wall_nx", (-ix - t / 2, 0.0, h / 2), (t / 2, iy + t, h / 2)),
        ("wall_py", (0.0, iy + t / 2, h / 2), (ix, t / 2, h / 2)),
        ("wall_ny", (0.0, -iy - t / 2, h / 2), (ix, t / 2, h / 2)),
    ]


def _box(box: BoxSpec) -> str:
    geoms = "".join(
        f'<geom name="{box.name}/{part}" class="scene" type="box" pos="{_v(pos)}" size="{_v(half)}" '
        f'rgba="{_v(box.rgba)}"/>'
        for part, pos, half in box_geoms(box)
    )
    return f'<body name="{box.name}" pos="{_v(box.position)}">{geoms}</body>'


def _camera(scene: Scene) -> str:
    right, up, _ = look_at_axes(scene.camera)
    return (
        f'<camera name="scene" pos="{_v(scene.camera.eye)}" xyaxes="{_v(right)} {_v(up)}" '
        f'fovy="{scene.camera.fovy_deg}"/>'
    )


def build_mjcf(scene: Scene, ee_offset: float | None = None, ee_lateral: float | None = None) -> str:
    """The whole scene as an MJCF string; the end-effector offsets default to the core's kinematics."""
    ee = kinematics.EE_OFFSET if ee_offset is None else ee_offset
    lateral = getattr(kinematics, "EE_LATERAL", 0.0) if ee_lateral is None else ee_lateral
    hx, hy = scene.table_half_extents
    cam = scene.camera
    base_h = kinematics.JOINT_ORIGINS[0][0][2]
    actuators = []
    for i in range(scene.robot.joint_count):
        lo, hi = scene.robot.joint_limits[i]
        actuators.append(
            f'<position name="joint{i + 1}" joint="joint{i + 1}" kp="{JOINT_KP[i]}" ctrlrange="{lo:.9g} {hi:.9g}" '
            f'forcerange="{-TORQUE_LIMITS[i]} {TORQUE_LIMITS[i]}"/>'
        )
    for side in ("left", "right"):
        actuators.append(
            f'<position name="finger_{side}" joint="finger_{side}" kp="{GRIPPER.kp}" ctrlrange="0 {GRIPPER.travel}" '
            f'forcerange="{-GRIPPER.force_limit} {GRIPPER.force_limit}"/>'
        )
    body = "\n".join(
        [
            _camera(scene),
            '<light name="sun" directional="true" pos="0 0 3" dir="0.2 0.1 -1" diffuse="0.6 0.6 0.6" '
            'specular="0.1 0.1 0.1" castshadow="false"/>',
            f'<geom name="ground" class="scene" type="plane" pos="0 0 {GROUND_Z}" size="4 4 0.1" '
            'rgba="0.35 0.37 0.4 1"/>',
            f'<geom name="table" class="scene" type="box" pos="0 0 {scene.table_height - TABLE_THICKNESS / 2:.9g}" '
            f'size="{hx} {hy} {TABLE_THICKNESS / 2}" rgba="0.82 0.75 0.62 1" '
            f'friction="{TABLE_FRICTION} 0.005 0.0001"/>',
            '<body name="link0">',
            f'<geom name="link0" class="arm" type="cylinder" fromto="0 0 0 0 0 {base_h:.9g}" size="0.075"/>',
            _arm(scene, ee, lateral),
            "</body>",
            *(_cube(c) for c in scene.cubes),
            *(_box(b) for b in scene.boxes),
        ]
    )
    return f"""<mujoco model="poel_tabletop">
<compiler angle="radian" autolimits="true"/>
<option timestep="{1.0 / scene.physics_hz:.12g}" integrator="implicitfast" cone="elliptic" impratio="10"/>
<statistic extent="1" center="0.4 0 0.2"/>
<visual>
  <global offwidth="{MAX_RENDER_SIZE}" offheight="{MAX_RENDER_SIZE}"/>
  <map znear="{cam.near}" zfar="{cam.far}"/>
  <quality shadowsize="0" offsamples="{OFFSCREEN_SAMPLES}"/>
  <headlight ambient="0.35 0.35 0.35" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
</visual>
<default>
  <default class="arm"><geom contype="2" conaffinity="1" rgba="0.92 0.45 0.1 1"/></default>
  <default class="scene"><geom contype="1" conaffinity="1"/></default>
</default>
<worldbody>
{body}
</worldbody>
<actuator>
{chr(10).join(actuators)}
</actuator>
</mujoco>
"""


def scene_geom_names(scene: Scene) -> dict[str, list[str]]:
    """Scene-object name -> names of its geoms (for segmentation)."""
    names = {c.name: [c.name] for c in scene.cubes}
    for b in scene.boxes:
        names[b.name] = [f"{b.name}/{part}" for part, _, _ in box_geoms(b)]
    return names

