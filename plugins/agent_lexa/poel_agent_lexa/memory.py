"""Keep freed memory in the process instead of handing it back to the kernel after every tensor.

glibc serves every allocation above ``M_MMAP_THRESHOLD`` (128 KiB at first,
at most 32 MiB by its own adjustment) with a fresh ``mmap`` and returns it
with ``munmap`` on free. An update of the paper preset allocates tensors of
up to 96 MB (the ensemble's (10, 12000, 400) activations) hundreds of times,
so every one of them is page-faulted and zeroed by the kernel again: about
40% of the ensemble's time on this CPU. Raising the thresholds makes freed
blocks reusable; what is computed does not change, only where the memory
comes from. The cost: the process keeps its peak heap (resident memory does
not shrink after a large update).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_applied = False


def keep_freed_memory(mmap_threshold: int = 1 << 30, trim_threshold: int = 2**31 - 1) -> bool:
    """Tune glibc's allocator once per process; False where there is no glibc (macOS, musl, Windows)."""
    global _applied
    if _applied:
        return True
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    ok = mallopt(_M_MMAP_THRESHOLD, mmap_threshold) == 1  # both are C ints: at most 2**31 - 1
    ok = ok and mallopt(_M_TRIM_THRESHOLD, trim_threshold) == 1
    _applied = ok
    return ok
