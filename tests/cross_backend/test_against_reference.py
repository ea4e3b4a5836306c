"""Every installed simulator held to the conformance kit's cross-backend checks.

PyBullet, the reference, meets the core's task (``TaskConformance``); every
other installed simulator meets it too and is compared with PyBullet
(``CrossBackendConformance``), the same subclass a simulator package outside
this repository writes. A difference that is known and accepted is a
strict xfail through ``known_gaps``: when it closes, the check fails until
its entry here is removed.
"""

from __future__ import annotations

from poel_task_tabletop.testing import CrossBackendConformance, TaskConformance
from poel_task_tabletop.testing.pairs import REFERENCE

from poel_core.registry import get_registry


class TestPyBulletTask(TaskConformance):
    simulator_name = REFERENCE


class TestMujocoAgainstPyBullet(CrossBackendConformance):
    simulator_name = "mujoco"
    known_gaps = {
        "test_pushed_cubes_end_within_3_cm": "after the pusher stops, the cube slides on by different amounts "
        "(contact and friction models differ; up to 10 cm apart, both inside the push radius)",
        "test_held_cube_closures_agree_within_a_tenth": "the jaws differ (PyBullet's SDF gripper has hinged "
        "fingers, MuJoCo's slide), so the closure at which a 5 cm cube stops them differs",
        "test_goal_images_hide_the_same_objects": "the arm's link shapes differ (capsules in MuJoCo, the URDF "
        "meshes in PyBullet), so in some goal images the arm hides different objects",
    }


# any other installed simulator is held to the reference as well, with no known gaps
for _name in get_registry().names("simulator"):
    if _name not in (REFERENCE, "mujoco"):
        _cls = f"Test{_name.title().replace('_', '')}AgainstPyBullet"
        globals()[_cls] = type(_cls, (CrossBackendConformance,), {"simulator_name": _name, "__module__": __name__})
