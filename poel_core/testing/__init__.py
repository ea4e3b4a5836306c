"""Conformance kit for POEL backends, published as a pytest plugin.

A backend package subclasses a mixin and supplies one fixture; ``capabilities``
flags select the optional checks (see ``docs/plugins.md``)::

    class TestMine(InterpreterConformance):
        capabilities = {"text", "exact"}

        @pytest.fixture
        def interpreter(self):
            return MyInterpreter()

The kernel's kit needs no task and no physics engine; the checks that need
the tabletop task (its goals and environment, and a simulator held to the
PyBullet reference with one ``CrossBackendConformance`` subclass) ship with
the task, in ``poel_task_tabletop.testing``. Outside pytest the ``check_*``
functions raise ``AssertionError`` naming the broken rule.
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
