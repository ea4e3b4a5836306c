"""Conformance kit for POEL backends, published as a pytest plugin.

A backend package reuses the kit by subclassing a mixin and supplying one
fixture::

    from poel_core.testing import InterpreterConformance

    class TestMine(InterpreterConformance):
        @pytest.fixture
        def interpreter(self):
            return MyInterpreter()

        capabilities = {"text", "exact"}   # flags select the optional checks

A simulator is held to the PyBullet reference the same way: subclass
``CrossBackendConformance`` and set ``simulator_name`` (see
``poel_core.testing.cross``).

Outside pytest, the ``check_*`` functions run the same checks and raise
``AssertionError`` with a message naming the broken rule.
"""

from .checks import check_detector, check_interpreter, check_reward, check_simulator
from .cross import CrossBackendConformance, TaskConformance
from .mixins import DetectorConformance, InterpreterConformance, RewardConformance, SimulatorConformance

__all__ = [
    "CrossBackendConformance",
    "DetectorConformance",
    "InterpreterConformance",
    "RewardConformance",
    "SimulatorConformance",
    "TaskConformance",
    "check_detector",
    "check_interpreter",
    "check_reward",
    "check_simulator",
]
