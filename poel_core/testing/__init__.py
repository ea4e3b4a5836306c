"""Conformance kit for POEL backends, published as a pytest plugin (examples: ``docs/plugins.md``).

A backend package subclasses a mixin, supplies its fixture and sets ``capabilities``; outside pytest the
``check_*`` functions raise ``AssertionError``. The checks that need the tabletop task, and the cross-backend
pair checks against PyBullet (one ``CrossBackendConformance`` subclass), are in ``poel_task_tabletop.testing``.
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
