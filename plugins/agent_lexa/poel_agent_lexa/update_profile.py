"""Where one update's time goes: ATen operations by self time, and how fast its matrix products run.

``poel bench agent --profile`` answers the question a speed-up starts from:
is the update bound by arithmetic (its matrix products, at the rate the
BLAS reaches on this CPU) or by the number of small operations around them?
The profile is taken with ``torch.profiler`` over a few updates; the
profiler adds a few microseconds per operation, so its total is larger than
``full_update_s`` and only the shares are meant to be read. The matrix
products' rate is their estimated floating-point operations (the
profiler's ``with_flops``) over their self time, set against the rate of one
large product (1024 x 1024 x 1024) on the same thread: the best the BLAS
does on this machine.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

#: ATen operations that are matrix products (their FLOPs are estimated by the profiler).
MATMUL_OPS = ("aten::mm", "aten::addmm", "aten::bmm", "aten::baddbmm", "aten::matmul", "aten::linear")


def gemm_peak_gflops(size: int = 1024, repeats: int = 5) -> float:
    """GFLOP/s of one (size x size) @ (size x size) fp32 product on the current torch threads."""
    import torch

    a, b = torch.randn(size, size), torch.randn(size, size)
    a @ b  # warm-up
    t = time.perf_counter()
    for _ in range(repeats):
        a @ b
    return 2 * size**3 * repeats / (time.perf_counter() - t) / 1e9


def profile_update(fn: Callable[[], Any], updates: int = 3, top: int = 12) -> dict[str, Any]:
    """Profile ``updates`` calls of ``fn`` (one update each); per-update figures, shares of the self time."""
    from torch.profiler import ProfilerActivity, profile

    with profile(activities=[ProfilerActivity.CPU], with_flops=True) as prof:
        for _ in range(updates):
            fn()
    events = [e for e in prof.key_averages() if e.key.startswith("aten::")]
    total_us = sum(e.self_cpu_time_total for e in events)
    mm = [e for e in events if e.key in MATMUL_OPS]
    mm_us = sum(e.self_cpu_time_total for e in mm)
    mm_flops = sum(e.flops for e in mm)
    rows = sorted(events, key=lambda e: e.self_cpu_time_total, reverse=True)[:top]
    return {
        "profile_updates": updates,
        "profile_aten_events_per_update": sum(e.count for e in events) / updates,  # nested calls too
        "profile_aten_self_s_per_update": total_us / 1e6 / updates,
        "profile_matmul_share": mm_us / total_us if total_us else 0.0,
        "profile_matmul_gflops": mm_flops / mm_us / 1e3 if mm_us else 0.0,
        "profile_gemm_peak_gflops": gemm_peak_gflops(),
        "profile_top_ops": [{"op": e.key, "calls_per_update": e.count / updates,
                             "self_ms_per_update": e.self_cpu_time_total / 1e3 / updates,
                             "share": e.self_cpu_time_total / total_us if total_us else 0.0} for e in rows],
    }
