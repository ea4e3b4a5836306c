"""The two-finger gripper of ``kuka_with_gripper2.sdf`` behind a closure in [0, 1].

Joints (indices in the loaded body): 7 ``gripper_to_arm`` (held at 0), 8
and 11 the two finger hinges (mirrored angles), 10 and 13 the fingertip
hinges (held at 0). Closure 0 opens the fingertips 10 cm apart, wide enough
around a 5 cm cube; closure 1 closes them fully. The finger motors are force
limited, so closing on a cube squeezes it instead of driving through it.
"""

from __future__ import annotations

WRIST = 7
LEFT, RIGHT = 8, 11  # finger hinges: left angle = -a, right angle = +a
TIPS = (10, 13)
OPEN_ANGLE = 0.3  # finger hinge angle at closure 0 (rad)
FINGER_FORCE = 6.0  # N m per finger hinge: ~45 N squeeze at the tips, far above a 0.1 kg cube's weight
TIP_FORCE = 3.0
WRIST_FORCE = 50.0


def closure_to_angle(closure: float) -> float:
    """Hinge angle (rad) for a closure in [0, 1]."""
    return OPEN_ANGLE * (1.0 - min(max(float(closure), 0.0), 1.0))


def angle_to_closure(left: float, right: float) -> float:
    """Closure in [0, 1] from the two measured hinge angles."""
    a = (right - left) / 2.0
    return min(max(1.0 - a / OPEN_ANGLE, 0.0), 1.0)


def targets(closure: float) -> tuple[list[int], list[float], list[float]]:
    """Joint indices, position targets and forces that command ``closure``."""
    a = closure_to_angle(closure)
    joints = [WRIST, LEFT, RIGHT, *TIPS]
    return joints, [0.0, -a, a, 0.0, 0.0], [WRIST_FORCE, FINGER_FORCE, FINGER_FORCE, TIP_FORCE, TIP_FORCE]
