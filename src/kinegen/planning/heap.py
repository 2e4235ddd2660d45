"""Keep the solver's freed memory in the process heap while it runs (glibc only).

MUMPS allocates its factor storage at every factorization and frees it after. glibc
serves blocks that large with mmap and gives them back on free, and it trims the heap
top beyond its trim threshold, so every IPOPT iteration started on fresh pages that the
kernel zero-fills: 20-30 % of an iteration's CPU time was system time (minimum jerk at
100 knots: 35 of 112 ms in the search direction of a 3-iteration re-plan). With both
thresholds raised for the duration of a solve the blocks are reused: the re-plan 0.165
-> 0.123 s CPU, the cold plan 0.56 -> 0.45 s. Afterwards the thresholds go to the values
glibc's own adaptive rule reaches after a large free (mmap 32 MB, trim twice that), so
the rest of the process keeps its usual behaviour. Elsewhere (not glibc) nothing changes.
"""

import ctypes
import ctypes.util

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
DURING = 256 * 2**20  # bytes: above the KKT factors of 1000 knots
AFTER_MMAP = 32 * 2**20  # glibc's DEFAULT_MMAP_THRESHOLD_MAX on 64-bit
AFTER_TRIM = 2 * AFTER_MMAP


def _mallopt():
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None)
        libc.gnu_get_libc_version  # noqa: B018 (an AttributeError off glibc)
        return libc.mallopt
    except (OSError, AttributeError):
        return None


_MALLOPT = _mallopt()


class kept:
    """Context manager: the heap keeps freed blocks while inside."""

    def __enter__(self):
        if _MALLOPT is not None:
            _MALLOPT(M_MMAP_THRESHOLD, DURING)
            _MALLOPT(M_TRIM_THRESHOLD, DURING)
        return self

    def __exit__(self, *exc):
        if _MALLOPT is not None:
            _MALLOPT(M_MMAP_THRESHOLD, AFTER_MMAP)
            _MALLOPT(M_TRIM_THRESHOLD, AFTER_TRIM)
        return False
