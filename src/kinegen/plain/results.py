"""Status bookkeeping shared by every solver: the Result tuple, first-cause flags, blocks.

The status and limit codes are kinegen.status's, the numbers every backend renders.
"""

import math
from typing import NamedTuple

import numpy

from kinegen.arrays import rows
from kinegen.status import CODE, LIMIT

OK, BAD_INPUT, UNREACHABLE, JOINT_LIMIT = (
    CODE[n] for n in ("OK", "BAD_INPUT", "UNREACHABLE", "JOINT_LIMIT")
)
SINGULAR, NO_CONVERGENCE = CODE["SINGULAR"], CODE["NO_CONVERGENCE"]
WRONG_MODE, AMBIGUOUS = CODE["WRONG_MODE"], CODE["AMBIGUOUS"]
LIMIT_NONE, LIMIT_STROKE, LIMIT_ACTIVE_ANGLE = LIMIT["NONE"], LIMIT["STROKE"], LIMIT["ACTIVE_ANGLE"]
LIMIT_CONE, LIMIT_TILT = LIMIT["CONE"], LIMIT["TILT"]
LIMIT_RAIL_REACH, LIMIT_LEG_REACH = LIMIT["RAIL_REACH"], LIMIT["LEG_REACH"]


class Result(NamedTuple):
    """A solver's answer: value (NaN on failed rows), and per row the status (OK = 0),
    the leg to blame and the LIMIT_* code (docs/conventions.md, "Limits")."""

    value: numpy.ndarray
    status: numpy.ndarray
    leg: numpy.ndarray  # 1..3 where a leg is to blame, else 0
    limit: numpy.ndarray  # LIMIT_* code


def new_status(batch):
    """Zeroed (status, leg, limit) arrays of shape batch: every row OK until flagged."""
    z = numpy.zeros(batch, dtype=numpy.int64)
    return z, z.copy(), z.copy()


def flag(status, leg, limit, where, code, leg_no=0, limit_code=LIMIT_NONE):
    """Record a failure where none is recorded yet (the first cause wins)."""
    where = where & (status == OK)
    status[where] = code
    leg[where] = leg_no
    limit[where] = limit_code


def flag_legs(status, leg, limit, bad, code, limit_code):
    """bad: (..., 3) per-leg failure; the lowest failing leg is reported."""
    for i in range(3):
        flag(status, leg, limit, bad[..., i], code, i + 1, limit_code)


def in_blocks(solver, x, previous, function, argument, block_rows):
    """``solver(x, previous)`` over blocks of block_rows rows of a long batch.

    Each block's temporaries stay in the CPU caches: on 1e5 rows IK ran 1.3-1.5x and FK
    about 1.15x faster in blocks of 16384 than in one call. Rows are independent, so the
    result is the same; ``previous`` is broadcast against ``x`` first. The arguments are
    checked first (named ``function``'s ``argument`` and ``previous`` in errors).
    """
    x = rows(x, argument, 6, function)
    previous = rows(previous, "previous", 6, function, optional=True)
    if previous is not None:
        batch = numpy.broadcast_shapes(x.shape[:-1], previous.shape[:-1])
        previous = numpy.broadcast_to(previous, batch + previous.shape[-1:])
        x = numpy.broadcast_to(x, batch + x.shape[-1:])
    batch = x.shape[:-1]
    n = math.prod(batch)
    if n <= block_rows:
        return solver(x, previous)
    x = x.reshape(n, x.shape[-1])
    if previous is not None:
        previous = previous.reshape(n, previous.shape[-1])
    parts = []
    for i in range(0, n, block_rows):
        block = None if previous is None else previous[i : i + block_rows]
        parts.append(solver(x[i : i + block_rows], block))
    fields = [numpy.concatenate([getattr(r, f) for r in parts]) for f in Result._fields]
    return Result(*(a.reshape(batch + a.shape[1:]) for a in fields))


def finish(value, status, leg, limit):
    value = numpy.array(value, dtype=float, copy=True)
    value[status != OK] = numpy.nan
    return Result(value, status, leg, limit)


def wrap(angle):
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def previous_ok(previous, *bounds):
    """(...,) bool: a previous state that is finite and within PREVIOUS_*_MAX."""
    with numpy.errstate(invalid="ignore"):
        return (numpy.abs(previous) <= numpy.array(bounds)).all(-1)


def finite_out(value, function, *inputs):
    """value, or ArithmeticError on overflow; rows with a non-finite input all NaN."""
    bad = numpy.zeros(inputs[0].shape[:-1], dtype=bool)
    for x in inputs:
        bad = bad | ~numpy.isfinite(x).all(-1)
    value = numpy.array(value, dtype=float, copy=True)
    value[bad] = numpy.nan
    if not numpy.isfinite(value[~bad]).all():
        raise ArithmeticError(f"{function}: the result overflows (inputs too large)")
    return value
