"""glibc's malloc told to keep freed memory: the planner's numpy temporaries (a few MB per decision) are
otherwise handed back to the kernel and faulted in again page by page on every decision."""

from __future__ import annotations

import ctypes
import ctypes.util

_M_TRIM_THRESHOLD = -1     # mallopt parameter numbers, from glibc's malloc.h
_M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD = 32 * 2**20    # bytes: blocks below this come from the heap (glibc's largest allowed value)
TRIM_THRESHOLD = 256 * 2**20   # bytes of free memory at the heap's top kept before it is returned


def keep_freed_memory() -> bool:
    """Serve arrays up to MMAP_THRESHOLD from the heap and keep up to TRIM_THRESHOLD of it once freed.

    Returns False where the C library has no `mallopt` (not glibc): nothing changes there. Forked
    children inherit the setting.
    """
    try:
        mallopt = ctypes.CDLL(ctypes.util.find_library('c') or 'libc.so.6').mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD))
