"""Freed large arrays go back to the system (glibc's malloc), so a process's peak is its data.

glibc maps allocations above its mmap threshold (128 kB) and unmaps them when freed, but
after the first such free it raises the threshold to that size, up to 32 MB. From then on
an hour's full-length arrays (14 MB each at 500 Hz) come from the heap, whose freed middle
is kept, not returned, and a later array may not fit the holes: the analysis of an hour of
phyphox at 500 Hz peaked 15 MB higher (425 MB against 410 MB, ``benchmarks/read_speed.py``).
A fixed threshold keeps them mapped; the cost is the system zeroing the pages of each new
large array (0.1-0.4 s of CPU over that analysis). Elsewhere (musl, macOS) this is a no-op.
"""

from __future__ import annotations

import ctypes

#: ``mallopt``'s parameter of the mmap threshold (glibc's ``malloc.h``).
M_MMAP_THRESHOLD = -3
#: The threshold set [bytes]: arrays of a second and more at 500 Hz are mapped.
MMAP_THRESHOLD_BYTES = 1 << 20


def map_large_arrays() -> bool:
    """Fix glibc's mmap threshold at :data:`MMAP_THRESHOLD_BYTES`; whether it was set."""
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # not glibc
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES))
