"""The tabletop task's part of the conformance kit: a simulator against the task, and against PyBullet.

::

    from poel_task_tabletop.testing import CrossBackendConformance

    class TestMineAgainstPyBullet(CrossBackendConformance):
        simulator_name = "mine"

``SimulatorConformance`` is the kernel's single-simulator kit plus the
tabletop environment (gymnasium's checker) over the simulator.
"""

from .cross import CrossBackendConformance, TaskConformance
from .simulator import SimulatorConformance, check_gymnasium_env, check_simulator

__all__ = ["CrossBackendConformance", "SimulatorConformance", "TaskConformance", "check_gymnasium_env",
           "check_simulator"]
