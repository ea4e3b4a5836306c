"""Nested torch state <-> numpy for the torch plugins' checkpoints (arrays and JSON, never pickles)."""

from __future__ import annotations

from typing import Any

import numpy as np


def to_numpy(obj: Any) -> Any:
    """Tensors (anywhere in dicts/lists) -> numpy copies; everything else unchanged."""
    if hasattr(obj, "detach") and hasattr(obj, "cpu"):
        return obj.detach().cpu().numpy().copy()
    if isinstance(obj, dict):
        return {k: to_numpy(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_numpy(v) for v in obj]
    return obj


def to_torch(obj: Any, device: str = "cpu") -> Any:
    """Inverse of :func:`to_numpy`; digit-string keys (optimiser state ids after JSON) become ints."""
    import torch

    if isinstance(obj, np.ndarray):
        return torch.from_numpy(np.array(obj)).to(device)
    if isinstance(obj, dict):
        return {(int(k) if isinstance(k, str) and k.isdigit() else k): to_torch(v, device) for k, v in obj.items()}
    if isinstance(obj, list):
        return [to_torch(v, device) for v in obj]
    return obj
