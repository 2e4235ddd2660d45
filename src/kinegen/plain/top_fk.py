"""Global forward kinematics of the top 3-RRS module: every mode, then the choice.

The resultant's real roots (plain.top_global) give starts for Newton on the loop
closures; the polished, deduplicated modes fill fixed slots (TopModes). top_fk6 picks
the working mode (rules 1-4) or the mode nearest a previous pose, through the
certified tracking fast path (plain.top_tracking) where it applies.

Solvers take the generated module first (``kin``; see kinegen.plain).
"""

import math
from typing import NamedTuple

import numpy

from kinegen.arrays import rows

from .bernstein import unit_real_roots
from .ik import top_ik_full
from .results import (
    AMBIGUOUS,
    BAD_INPUT,
    JOINT_LIMIT,
    LIMIT_ACTIVE_ANGLE,
    OK,
    SINGULAR,
    UNREACHABLE,
    WRONG_MODE,
    Result,
    finish,
    flag,
    flag_legs,
    new_status,
    wrap,
)
from .top_global import (
    top_back_substitute,
    top_dedupe_rows,
    top_polish,
    top_principal_branch,
    top_resultant_coefficients,
)
from .top_newton import estimate_seed
from .top_terms import (
    flag_top_limits,
    top_distance,
    top_pose6_principal,
    top_previous_ok,
    top_terms,
)
from .top_tracking import top_tracked


class TopModes(NamedTuple):
    """Every real assembly mode of the top module for some theta_i1 (..., 3).

    M = TOP_POLY_DEGREE + 1 slots (the last for the root x2 = inf, theta_22 = pi/2).
    poses (..., M, 3): (q_z, psi_x, psi_y) with psi_z on its principal branch;
    valid (..., M); status (...); pose6 (..., M, 6); theta2 (..., M, 3) passive angles;
    in_mode (..., M): docs/conventions.md's top rules 1-4; residual (..., M): max |D_ij| [mm^2]
    after the final polish; accuracy (..., M): max |J^-1 D| [rad], the first-order
    error of theta2 left after it. Invalid slots hold NaN.
    """

    poses: numpy.ndarray
    valid: numpy.ndarray
    status: numpy.ndarray
    pose6: numpy.ndarray
    theta2: numpy.ndarray
    in_mode: numpy.ndarray
    residual: numpy.ndarray
    accuracy: numpy.ndarray


def top_fk_all(kin, theta1):
    """Every real assembly mode: (poses (..., M, 3), valid (..., M), status (...)).

    The shape of bottom_fk_all's answer; unfiltered by the tilt and cone limits (the
    active-angle range is checked, as the stroke is in bottom_fk_all). See TopModes
    and top_fk_modes for the passive angles and the per-mode accuracy.
    """
    m = top_candidates(kin, rows(theta1, "theta1", 3, "top_fk_all"))[0]
    return m.poses, m.valid, m.status


def top_fk_modes(kin, theta1):
    """All real modes with their passive angles and accuracy (TopModes)."""
    return top_candidates(kin, rows(theta1, "theta1", 3, "top_fk_modes"))[0]


# Rows per global solve: its temporaries (~25 Newton starts a row) then stay in the CPU
# caches: top_fk_all took 69 against 98 us a row on 20,000 whole-workspace rows.
TOP_BLOCK_ROWS = 2048


def top_candidates(kin, theta1, extra=None):
    """TopModes of theta1 (..., 3), and leg, limit, cos_tilt, link_c per mode slot.

    Flat over the real roots: the polynomial's real roots and cluster starts
    (top_root_starts), their kept back-substituted pairs and the polished modes go on,
    as flat (K, ...) arrays with the row of each; they fill the (..., M) slots at the
    end. A certified simple root of P is one mode (one branch's D_13 vanishes), so only
    its pair of least |D_13| is kept; a cluster start keeps every pair below
    TOP_PAIR_TOL (two or three modes share nearly one theta_22 there, on different
    branches). Newton also starts from estimate_seed and from ``extra`` (..., k, 3)
    passive angles (the previous state's): where modes crowd, P's roots are only good
    to ~1e-4 and a mode could be missed; a start near the mode sought finds it (a start
    only ever adds a mode that passes the same tests).
    """
    batch = theta1.shape[:-1]
    n = math.prod(batch)
    if n <= TOP_BLOCK_ROWS:
        return _top_candidates_block(kin, theta1, extra)
    flat = theta1.reshape(n, 3)
    if extra is not None:
        extra = numpy.broadcast_to(extra, batch + extra.shape[-2:]).reshape(n, -1, 3)
    parts = [
        _top_candidates_block(
            kin,
            flat[i : i + TOP_BLOCK_ROWS],
            None if extra is None else extra[i : i + TOP_BLOCK_ROWS],
        )
        for i in range(0, n, TOP_BLOCK_ROWS)
    ]

    def cat(arrays):
        return numpy.concatenate(arrays).reshape(batch + arrays[0].shape[1:])

    modes = TopModes(*(cat([p[0][f] for p in parts]) for f in range(len(TopModes._fields))))
    return (modes, *(cat([p[k] for p in parts]) for k in range(1, 5)))


def _top_candidates_block(kin, theta1, extra):
    """top_candidates of one block of rows."""
    batch = theta1.shape[:-1]
    theta1 = theta1.reshape(-1, 3)
    status, leg, limit = new_status(theta1.shape[:-1])
    flag(status, leg, limit, ~numpy.isfinite(theta1).all(-1), BAD_INPUT)
    out = (theta1 < kin.THETA_MIN) | (theta1 > kin.THETA_MAX)
    flag_legs(status, leg, limit, out, JOINT_LIMIT, LIMIT_ACTIVE_ANGLE)
    # Failed rows (NaN, or beyond a limit: 1e308 overflows the seed) take home's angles.
    safe = numpy.where((status == OK)[:, None], theta1, kin.HOME_ACTUATORS[3:])
    c1, s1 = numpy.cos(safe), numpy.sin(safe)
    e12, e13, e23 = kin.top_biquadratic(c1, s1)
    R = kin.top_resultant_x1(e12.reshape(-1, 9), e13.reshape(-1, 9)).R
    coeffs = top_resultant_coefficients(R, e23)
    degenerate = ~numpy.isfinite(coeffs).all(-1) | (numpy.abs(coeffs).max(-1) < kin.SINGULAR_TOL)
    flag(status, leg, limit, degenerate, SINGULAR)
    coeffs = numpy.where(degenerate[..., None], 1.0, coeffs)
    row, theta22, cluster = top_root_starts(kin, coeffs, status == OK)
    m12, m13, m23 = kin.top_pair_forms(c1, s1)
    cand, d13 = top_back_substitute(theta22, m12[row], m13[row], m23[row])  # (K, 4, 3), (K, 4)
    keep = (d13 <= d13.min(-1, keepdims=True)) | (
        cluster[:, None] & (d13 <= kin.TOP_PAIR_TOL * kin.TOP_RESIDUAL_SCALE)
    )
    row, start = numpy.repeat(row, 4)[keep.ravel()], cand[keep]
    seeds = estimate_seed(kin, safe)[:, None, :]
    if extra is not None:
        more = numpy.broadcast_to(extra, batch + extra.shape[-2:]).reshape(-1, extra.shape[-2], 3)
        seeds = numpy.concatenate([seeds, more], 1)
    live = (status == OK)[:, None] & numpy.isfinite(seeds).all(-1)
    row = numpy.concatenate([row, numpy.nonzero(live)[0]])
    start = numpy.concatenate([start, seeds[live]])
    order = numpy.argsort(row, kind="stable")  # rows ascending, as the slots need
    row, start = row[order], start[order]
    # Newton (Eq. 25) on the original D from each kept pair, accepted by its residual
    # and its next step (TOP_RESIDUAL_TOL, TOP_ACCURACY_TOL).
    good = numpy.isfinite(start).all(-1)
    row, start = row[good], start[good]
    theta2, res, acc, ok = top_polish(
        kin.top_constraints_trig, c1[row], s1[row], start, kin.TOP_POLISH_MAX_ITER + 1,
        kin.TOP_RESIDUAL_TOL, kin.TOP_ACCURACY_TOL, kin.TOP_STEP_MAX,
    )  # fmt: skip
    row, theta2, res, acc = row[ok], wrap(theta2[ok]), res[ok], acc[ok]
    first = top_dedupe_rows(row, theta2, kin.TOP_DEDUPE_TOL)
    row, theta2, res, acc = row[first], theta2[first], res[first], acc[first]
    slot = numpy.arange(row.size) - numpy.searchsorted(row, row, "left")
    # More distinct modes than the bound: the elimination has degenerated (never seen).
    flag(status, leg, limit, numpy.bincount(row, minlength=status.size) > kin.TOP_MODES, SINGULAR)
    fit = slot < kin.TOP_MODES
    row, slot, theta2, res, acc = row[fit], slot[fit], theta2[fit], res[fit], acc[fit]
    pose6, in_mode, tilt, link = top_terms(kin, safe[row], theta2)
    pose6 = top_principal_branch(pose6)

    def slots(values, fill=numpy.nan):
        full = numpy.full((status.size, kin.TOP_MODES) + values.shape[1:], fill, dtype=values.dtype)
        full[row, slot] = values
        return full.reshape(batch + full.shape[1:])

    valid = slots(numpy.ones(row.size, dtype=bool), False)
    status = status.reshape(batch)
    flag(status, leg.reshape(batch), limit.reshape(batch), ~valid.any(-1), UNREACHABLE)
    pose6 = slots(pose6)
    modes = TopModes(
        pose6[..., 2:5], valid, status, pose6, slots(theta2), slots(in_mode, False),
        slots(res), slots(acc),
    )  # fmt: skip
    return modes, leg.reshape(batch), limit.reshape(batch), slots(tilt), slots(link)


def top_root_starts(kin, coeffs, live):
    """(row, theta_22) of P's real roots (coeffs (n, 17), highest power first), rows live.

    P(x) on |x| <= 1 and its reverse y^16 P(1 / y) on |y| <= 1 (x = 1 / y: the root
    x = inf, theta_22 = TOP_OFFSET + pi, is y = 0) by Bernstein subdivision
    (plain.bernstein), with the midpoint and ends of every run of pieces it cannot
    resolve (close or rounding-level roots) as starts too; rows ascending.
    """
    rows = numpy.flatnonzero(live)
    low_first = coeffs[rows, ::-1]
    r1, x, c1 = unit_real_roots(low_first)
    r2, y, c2 = unit_real_roots(numpy.ascontiguousarray(coeffs[rows]))
    row = rows[numpy.concatenate([r1, r2])]
    cluster = numpy.concatenate([c1, c2])
    theta22 = numpy.concatenate(
        [kin.TOP_OFFSET + 2.0 * numpy.arctan(x), kin.TOP_OFFSET + numpy.pi - 2.0 * numpy.arctan(y)]
    )
    order = numpy.argsort(row, kind="stable")
    return row[order], theta22[order], cluster[order]


def top_fk6(kin, theta1, previous=None, limits=True):
    """top_fk with all six pose values; limits=False skips the tilt and cone tests (the
    chosen mode is returned wherever it lies, e.g. to follow a mode beyond them).

    With previous, rows the tracking fast path certifies (plain.top_tracking: Newton from the
    previous state, provably the global answer) skip the global solve."""
    theta1 = rows(theta1, "theta1", 3, "top_fk6")
    previous = rows(previous, "previous", 3, "top_fk6", optional=True)
    if previous is None:
        return top_fk6_global(kin, theta1, None, limits)
    batch = numpy.broadcast_shapes(theta1.shape[:-1], previous.shape[:-1])
    th1 = numpy.broadcast_to(theta1, batch + (3,)).reshape(-1, 3)
    prev = numpy.broadcast_to(previous, batch + (3,)).reshape(-1, 3)
    pose6, fast, cos_tilt, link_c = top_tracked(kin, th1, prev)
    status, leg, limit = new_status(fast.shape)
    if limits:
        flag_top_limits(kin, status, leg, limit, cos_tilt, link_c)
    rest = ~fast
    if rest.any():
        r = top_fk6_global(kin, th1[rest], prev[rest], limits)
        pose6[rest], status[rest], leg[rest], limit[rest] = r.value, r.status, r.leg, r.limit
    r = finish(pose6, status, leg, limit)
    return Result(*(a.reshape(batch + a.shape[1:]) for a in r))


def top_fk6_global(kin, theta1, previous, limits):
    """top_fk6 by the global solve: every real mode, then the rule or the nearest."""
    extra = None
    if previous is not None:  # Newton from the previous state's passive angles too
        ok_prev = top_previous_ok(kin, previous)
        prev_ik = top_ik_full(kin, numpy.where(ok_prev[..., None], previous, kin.HOME_POSE[3:]))
        extra = numpy.where((prev_ik.status == OK)[..., None], prev_ik.value[..., 3:], numpy.nan)
        extra = extra[..., None, :]
    modes, leg, limit, cos_tilt, link_c = top_candidates(kin, theta1, extra)
    status = modes.status
    if previous is None:
        count = modes.in_mode.sum(-1)
        flag(status, leg, limit, count == 0, WRONG_MODE)
        flag(status, leg, limit, count > 1, AMBIGUOUS)
        score = numpy.where(modes.in_mode, 0.0, numpy.inf)
    else:
        bad = ~top_previous_ok(kin, previous)
        prev6 = top_pose6_principal(kin, numpy.where(bad[..., None], kin.HOME_POSE[3:], previous))
        status = numpy.broadcast_to(status, numpy.broadcast_shapes(status.shape, bad.shape))
        status, leg, limit = (
            status.copy(),
            numpy.broadcast_to(leg, status.shape).copy(),
            (numpy.broadcast_to(limit, status.shape).copy()),
        )
        flag(status, leg, limit, bad, BAD_INPUT)
        dist = top_distance(
            kin, numpy.where(modes.valid[..., None], modes.pose6, 0.0), prev6[..., None, :]
        )
        score = numpy.where(modes.valid, dist, numpy.inf)
    best = numpy.argmin(score, axis=-1)
    pick = numpy.take_along_axis(modes.pose6, best[..., None, None], -2)[..., 0, :]
    tilt = numpy.take_along_axis(cos_tilt, best[..., None, None], -2)[..., 0, :]
    link = numpy.take_along_axis(link_c, best[..., None, None, None], -3)[..., 0, :, :]
    if limits:
        flag_top_limits(kin, status, leg, limit, tilt, link)
    return finish(pick, status, leg, limit)


def top_fk(kin, theta1, previous=None):
    """Top pose (..., 3) = (q_z, psi_x, psi_y) of active angles theta_i1 (..., 3).

    Every real assembly mode from the univariate polynomial (top_fk_modes), then:
    previous None: the one mode satisfying docs/conventions.md's top rules 1-4 (WRONG_MODE if
    none does, AMBIGUOUS if two do); previous (..., 3), a top pose: the mode nearest
    it by docs/conventions.md's metric. ``top_fk6`` returns all six (q_x, q_y, q_z, psi_x, psi_y,
    psi_z).
    """
    theta1 = rows(theta1, "theta1", 3, "top_fk")
    r = top_fk6(kin, theta1, rows(previous, "previous", 3, "top_fk", optional=True))
    return Result(r.value[..., 2:5], r.status, r.leg, r.limit)
