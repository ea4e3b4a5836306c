"""Backend-independent run machinery: run loop, run directory, replay, checkpoints, logs, evaluation.

Any agent plugin (see :mod:`poel_core.agent`) runs through :func:`run` over any
simulator backend; ``poel run`` and ``poel eval`` are thin wrappers.
"""

from __future__ import annotations

from .config import base_config, resolve_config
from .loop import RunOptions, evaluate_run, run

__all__ = ["RunOptions", "base_config", "evaluate_run", "resolve_config", "run"]
