"""Purpose labels over batches of positions, as the reward heads are trained on them.

:mod:`poel_task_tabletop.success` labels one ground-truth state; training needs the
same tests over many transitions and over positions that come from a
detector rather than the simulator. The thresholds are the same ones.
"""

from __future__ import annotations

import numpy as np

from . import thresholds as T

_EPS = 1e-9


def proximity(ee: np.ndarray, objects: np.ndarray) -> np.ndarray:
    """ee (..., 3), objects (..., K, 3) -> (..., K) bool: end effector within ``PROXIMITY_RADIUS``."""
    d = np.linalg.norm(np.asarray(objects) - np.asarray(ee)[..., None, :], axis=-1)
    return d <= T.PROXIMITY_RADIUS + _EPS


def lifting(objects: np.ndarray, initial_heights: np.ndarray) -> np.ndarray:
    """objects (..., K, 3), initial_heights (K,) or (..., K) -> (..., K) bool: raised >= ``LIFT_HEIGHT``."""
    return np.asarray(objects)[..., 2] - np.asarray(initial_heights) >= T.LIFT_HEIGHT - _EPS


def displacement(objects: np.ndarray, initial: np.ndarray) -> np.ndarray:
    """objects (..., K, 3), initial (K, 3) or (..., K, 3) -> (..., K) metres moved since the episode start."""
    return np.linalg.norm(np.asarray(objects) - np.asarray(initial), axis=-1)
