"""Keep the solver's freed memory in the process heap while it runs (glibc only).

MUMPS allocates its factor storage at every factorization and frees it after. glibc
serves blocks that large with mmap and gives them back on free, and it trims the heap
top beyond its trim threshold, so every IPOPT iteration started on fresh pages that the
kernel zero-fills: 20-30 % of an iteration's CPU time was system time (minimum jerk at
100 knots: 35 of 112 ms in the search direction of a 3-iteration re-plan). With both
thresholds raised for the duration of a solve the blocks are reused: the re-plan 0.165
-> 0.123 s CPU, the cold plan 0.56 -> 0.45 s.

Why the previous values are not restored: glibc has no way to read them (``mallopt``
only sets; ``mallinfo2`` and ``malloc_info`` do not report the thresholds), and its
default is not a value but a rule, the dynamic mmap threshold (from 128 KiB up to 32
MiB, raised whenever a freed mmapped block is larger, the trim threshold twice that),
which the first ``mallopt`` of either threshold switches off for good. So afterwards
the thresholds go to where that rule ends after a large free (mmap 32 MiB, trim 64
MiB), the values it would have reached on its own after the solver's first
factorization, and a caller that set its own values (``set_after``) gets those back
instead. Nested solves (a solve inside a solve) leave the outer one's values in place
until the outer one ends. Elsewhere (not glibc) nothing changes.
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
_AFTER = {"mmap": AFTER_MMAP, "trim": AFTER_TRIM}
_DEPTH = [0]  # solves running (nested)


def set_after(mmap, trim):
    """The thresholds (bytes) to leave behind after a solve, for a process that sets its
    own (glibc cannot tell this module what they were)."""
    _AFTER.update(mmap=int(mmap), trim=int(trim))


class kept:
    """Context manager: the heap keeps freed blocks while inside."""

    def __enter__(self):
        _DEPTH[0] += 1
        if _MALLOPT is not None and _DEPTH[0] == 1:
            _MALLOPT(M_MMAP_THRESHOLD, DURING)
            _MALLOPT(M_TRIM_THRESHOLD, DURING)
        return self

    def __exit__(self, *exc):
        _DEPTH[0] -= 1
        if _MALLOPT is not None and _DEPTH[0] == 0:
            _MALLOPT(M_MMAP_THRESHOLD, _AFTER["mmap"])
            _MALLOPT(M_TRIM_THRESHOLD, _AFTER["trim"])
        return False
