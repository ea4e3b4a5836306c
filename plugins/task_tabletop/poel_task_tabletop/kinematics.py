"""Forward and inverse kinematics of the iiwa + gripper, in plain numpy.

Goals store arm targets as end-effector positions ("above the blue cube");
the task turns them into joint angles here so that every simulator gets the
same joint targets and the goal suite stays backend independent. The chain
follows the joint origins of ``kuka_iiwa/model.urdf``; the end effector is the
point between the fingertip pads of ``kuka_iiwa/kuka_with_gripper2.sdf``,
``EE_OFFSET`` along the tool axis (local z) and ``EE_LATERAL`` along local y
from the joint-7 frame (that gripper's fingers sit 2.2 cm off the axis).
"""

from __future__ import annotations

import numpy as np

from .scene import DEFAULT_SCENE, RobotSpec

# (xyz, rpy) of each joint's origin relative to its parent link, from the URDF.
_PI = np.pi
JOINT_ORIGINS: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] = (
    ((0.0, 0.0, 0.1575), (0.0, 0.0, 0.0)),
    ((0.0, 0.0, 0.2025), (_PI / 2, 0.0, _PI)),
    ((0.0, 0.2045, 0.0), (_PI / 2, 0.0, _PI)),
    ((0.0, 0.0, 0.2155), (_PI / 2, 0.0, 0.0)),
    ((0.0, 0.1845, 0.0), (-_PI / 2, _PI, 0.0)),
    ((0.0, 0.0, 0.2155), (_PI / 2, 0.0, 0.0)),
    ((0.0, 0.081, 0.0), (-_PI / 2, _PI, 0.0)),
)
# Measured in PyBullet: the centre of the two fingertip links' boxes is at
# local (0, 0.0218, 0.2553) with the fingers closed and (0, 0.0218, 0.2505)
# half open; 0.25 is where a grasped 5 cm cube's centre sits.
EE_OFFSET = 0.25  # joint 7 -> point between the fingertips (m), local z
EE_LATERAL = 0.022  # the same point's offset along local y (m)
EE_CLEARANCE = 0.015  # extra height kept above a target point when planning: the fingertips clear the table (m)


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _rot_z(q: float) -> np.ndarray:
    c, s = np.cos(q), np.sin(q)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


_ORIGIN_R = [_rpy(*rpy) for _, rpy in JOINT_ORIGINS]
_ORIGIN_T = [np.array(xyz) for xyz, _ in JOINT_ORIGINS]


def forward(
    joints: np.ndarray, ee_offset: float = EE_OFFSET, ee_lateral: float = EE_LATERAL
) -> tuple[np.ndarray, np.ndarray]:
    """End-effector position (3,) and rotation (3, 3) of the joint-7 frame for joint angles (7,)."""
    R = np.eye(3)
    t = np.zeros(3)
    for i in range(7):
        t = t + R @ _ORIGIN_T[i]
        R = R @ _ORIGIN_R[i] @ _rot_z(float(joints[i]))
    return t + R[:, 2] * ee_offset + R[:, 1] * ee_lateral, R


def tool_axis(joints: np.ndarray) -> np.ndarray:
    """Direction (3,) the gripper points in; (0, 0, -1) when pointing down."""
    return forward(joints)[1][:, 2]


def inverse(
    target: np.ndarray,
    robot: RobotSpec = DEFAULT_SCENE.robot,
    seed: np.ndarray | None = None,
) -> np.ndarray:
    """Joint angles (7,) that put the end effector at ``target`` pointing down.

    Tries ``seed`` (default: home) first, then a few fixed elbow
    configurations, so the result is deterministic. Raises ValueError if the
    target is out of reach.
    """
    seeds = [np.array(robot.home if seed is None else seed, dtype=float)]
    seeds += [np.array([0.0, a, 0.0, b, 0.0, c, 0.0]) for a, b, c in _SEEDS]
    for s in seeds:
        s[0] = np.arctan2(target[1], target[0]) if seed is None else s[0]
        q, err = _solve(np.asarray(target, dtype=float), robot, s)
        if err < 2e-3:
            return q
    raise ValueError(f"target {np.round(target, 3).tolist()} is out of the arm's reach")


_SEEDS = ((0.3, -1.9, 0.9), (0.8, -1.2, 1.1), (-0.2, -2.0, 0.5), (1.2, -0.6, 1.3))


def _solve(
    target: np.ndarray,
    robot: RobotSpec = DEFAULT_SCENE.robot,
    seed: np.ndarray | None = None,
    iterations: int = 200,
    tolerance: float = 1e-4,
) -> tuple[np.ndarray, float]:
    """One damped-least-squares run from ``seed``; returns (joints (7,), position error).

    Damped least squares over the free joints only (the fixed joints stay at
    ``robot.fixed_value``); the residual stacks the position error (3,) and
    the tool-axis error (3,) so the gripper ends vertical.
    """
    q = np.array(seed, dtype=float)
    q[list(robot.fixed_joints)] = robot.fixed_value
    free = list(robot.free_joints)
    lo = np.array([robot.joint_limits[i][0] for i in free])
    hi = np.array([robot.joint_limits[i][1] for i in free])
    down = np.array([0.0, 0.0, -1.0])
    target = np.asarray(target, dtype=float)

    def residual(qq: np.ndarray) -> np.ndarray:
        pos, R = forward(qq)
        return np.concatenate([target - pos, 0.3 * (down - R[:, 2])])  # (6,)

    err = residual(q)
    for _ in range(iterations):
        if np.linalg.norm(err[:3]) < tolerance and np.linalg.norm(err[3:]) < tolerance:
            break
        J = np.zeros((6, len(free)))  # numeric Jacobian of the residual
        for k, j in enumerate(free):
            dq = q.copy()
            dq[j] += 1e-6
            J[:, k] = (residual(dq) - err) / -1e-6
        step = np.linalg.solve(J.T @ J + 1e-4 * np.eye(len(free)), J.T @ err)
        q[free] = np.clip(q[free] + step, lo, hi)
        err = residual(q)
    return q, float(np.linalg.norm(err[:3]) + np.linalg.norm(err[3:]))
