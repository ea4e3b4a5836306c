"""Conformance kit for POEL backends, published as a pytest plugin (examples: ``docs/plugins.md``).

A backend package subclasses a mixin, supplies its fixture and sets
``capabilities`` to select the optional checks; outside pytest the
``check_*`` functions raise ``AssertionError`` naming the broken rule. The
checks that need the tabletop task (and the cross-backend pair checks
against PyBullet, one ``CrossBackendConformance`` subclass) ship with the
task, in ``poel_task_tabletop.testing``.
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
