"""Conformance kit for POEL backends, published as a pytest plugin.

A backend package reuses the kit by subclassing a mixin and supplying one
fixture::

    from poel_core.testing import InterpreterConformance

    class TestMine(InterpreterConformance):
        @pytest.fixture
        def interpreter(self):
            return MyInterpreter()

        capabilities = {"text", "exact"}   # flags select the optional checks

The kernel's kit is generic: it needs no task and no physics engine. The
checks that need the tabletop task (its goals, kinematics, environment, and
a simulator held to the PyBullet reference with one subclass of
``CrossBackendConformance``) ship with the task, in
``poel_task_tabletop.testing``.

Outside pytest, the ``check_*`` functions run the same checks and raise
``AssertionError`` with a message naming the broken rule.
"""

from .checks import check_detector, check_interpreter, check_reward, check_simulator
from .mixins import DetectorConformance, InterpreterConformance, RewardConformance, SimulatorConformance

__all__ = [
    "DetectorConformance",
    "InterpreterConformance",
    "RewardConformance",
    "SimulatorConformance",
    "check_detector",
    "check_interpreter",
    "check_reward",
    "check_simulator",
]
