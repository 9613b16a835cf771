"""Keep freed memory in the process heap during long CPU benchmarks.

A planner step allocates and frees tensors of tens to hundreds of MB. glibc serves blocks that large
with mmap and returns them to the OS on free, so the next step page-faults every page back
(measured on the formation batch: 0.35 s of system time per step, a third of the step).
Raising the mmap and trim thresholds keeps those blocks in the heap for reuse. It only changes where
memory comes from, never a result; elsewhere than glibc it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util

M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3


def keep_freed_memory(threshold_bytes: int = 1 << 30) -> bool:
    """Ask glibc to keep freed blocks below `threshold_bytes` in the heap; True if it agreed."""
    name = ctypes.util.find_library("c")
    if name is None:
        return False
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    return bool(mallopt(M_MMAP_THRESHOLD, threshold_bytes)) and bool(mallopt(M_TRIM_THRESHOLD, 2 * threshold_bytes - 1))
