"""Importing ultralytics so that it never reaches the network, nor changes torch's threads.

``YOLO_OFFLINE`` must be set before the first import; training also passes
``amp=False`` (the AMP check downloads a model) and ``plots=False`` (plots
download a font). On import ultralytics also sets ``OMP_NUM_THREADS=1`` when
it is unset, which would quietly make torch single-threaded for the whole
process (the agent included); that is undone here.

Importing torchvision pulls in ``triton`` (through ``torch._dynamo``), whose
bundled LLVM crashes the process with a segmentation fault when Mesa's
LLVM-based EGL, which MuJoCo renders with, is already loaded; loaded the
other way round, both work. So when ``mujoco`` is not imported yet,
``torch._dynamo`` (and with it triton) is imported right away, before any
MuJoCo context can exist; when it is, triton is marked absent
(``sys.modules["triton"] = None``, which torch reads as "not installed"):
CPU inference never uses it.
"""

from __future__ import annotations

import os
import sys
from typing import Any

from poel_core.errors import missing_dependency


def yolo_class(verbose: bool = False) -> Any:
    """The ``ultralytics.YOLO`` class, imported offline.

    ``verbose`` only counts on the first import (ultralytics reads
    ``YOLO_VERBOSE`` once): training asks for its progress log, detection not.
    """
    os.environ["YOLO_OFFLINE"] = "true"
    os.environ.setdefault("YOLO_VERBOSE", "true" if verbose else "false")
    had_omp = "OMP_NUM_THREADS" in os.environ
    if "triton" not in sys.modules:
        if "mujoco" in sys.modules:
            sys.modules["triton"] = None  # type: ignore[assignment]
        else:
            import torch._dynamo  # noqa: F401  (loads triton now, before any MuJoCo context)
    try:
        import torch

        threads = torch.get_num_threads()
        from ultralytics import YOLO
    except ImportError as exc:
        raise missing_dependency("ultralytics", "detector_yolo", exc) from exc
    if not had_omp:
        os.environ.pop("OMP_NUM_THREADS", None)
        torch.set_num_threads(threads)
    return YOLO
