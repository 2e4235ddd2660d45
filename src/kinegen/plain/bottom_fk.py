"""Forward kinematics of the bottom 3-PRR module: every assembly mode and the choice.

The derived polynomial in t = tan(phi/2) gives the candidates; each real root is
back-substituted, polished by Newton on the loop closures and certified (a Kantorovich
test), then deduplicated. bottom_fk picks the working mode or the mode nearest a
previous pose, with a certified tracking fast path from it.

Solvers take the generated module first (``kin``; see kinegen.plain).
"""

import math

import numpy

from kinegen.arrays import rows

from .linalg3 import EPS, inv_norm3, solve3
from .results import (
    BAD_INPUT,
    JOINT_LIMIT,
    LIMIT_STROKE,
    OK,
    SINGULAR,
    UNREACHABLE,
    WRONG_MODE,
    Result,
    finish,
    flag,
    flag_legs,
    new_status,
    previous_ok,
    wrap,
)
from .roots import real_roots

# A candidate's verdict after its polish (the C backend's KG_NOT_A_SOLUTION, ...).
NOT_A_SOLUTION, CERTIFIED, UNCERTAIN = 0, 1, 2


def check_sliders(kin, d):
    status, leg, limit = new_status(d.shape[:-1])
    flag(status, leg, limit, ~numpy.isfinite(d).all(-1), BAD_INPUT)
    out = (d < kin.STROKE_MIN) | (d > kin.STROKE_MAX)
    flag_legs(status, leg, limit, out, JOINT_LIMIT, LIMIT_STROKE)
    return status, leg, limit


def polish_bottom(kin, d, pose, steps=None):
    """Newton steps on the three loop closures from each candidate pose, and a verdict.

    Returns (pose, verdict, eta, beta_gamma). The verdict is a Kantorovich test on the
    last step, in the variables x = (p_x, p_y, B phi): with J, F at the iterate before
    it, beta = ||J^-1||, eta = ||step|| + beta * (F's rounding error) and gamma the
    Lipschitz constant of J (constants.py), h = beta gamma eta <= 1/4 proves a root
    within eta (mm) of the returned pose and no other within 1 / (beta gamma) of the
    iterate (bottom_fk's fast path takes its own radius from eta and beta gamma).
    The double C runs these same fixed steps; the float C stops a run early once
    converged (bottom_step_done, C only: float's 6 and 8 steps were its cost on the M4F).
    """
    steps = kin.POLISH_STEPS if steps is None else steps
    solvable = numpy.ones(pose.shape[:-1], dtype=bool)
    for _ in range(steps):
        # A start far out (a previous state 9e3 mm away) may diverge until F overflows:
        # its step is then not finite and the candidate not solvable.
        with numpy.errstate(over="ignore", invalid="ignore"):
            F, J = kin.bottom_residual(d, pose)
        step = solve3(J, F)
        solvable &= numpy.isfinite(step).all(-1)
        pose = pose - numpy.where(numpy.isfinite(step), step, 0.0)
    pose[..., 2] = wrap(pose[..., 2])
    solution = solvable & (numpy.abs(F) <= kin.RESIDUAL_TOL).all(-1) & numpy.isfinite(pose).all(-1)
    scaled_J = J * numpy.array([1.0, 1.0, 1.0 / kin.METRIC_B])
    scaled_step = numpy.abs(step * numpy.array([1.0, 1.0, kin.METRIC_B]))
    beta = inv_norm3(scaled_J)
    with numpy.errstate(invalid="ignore", over="ignore"):
        eta = scaled_step.max(-1) + beta * EPS * kin.BOTTOM_NOISE
        certified = (eta <= kin.BOTTOM_STEP_CAP) & (beta * kin.BOTTOM_GAMMA * eta <= 0.25)
    verdict = numpy.where(solution, numpy.where(certified, CERTIFIED, UNCERTAIN), NOT_A_SOLUTION)
    return pose, verdict, eta, beta * kin.BOTTOM_GAMMA


def nearest_proved(kin, dist, eta, beta_gamma):
    """The tracking fast path's test (C: bottom_nearest_proved): the tracked solution x*
    is provably the one nearest previous. Kantorovich (Ortega and Rheinboldt 12.6.2,
    inf-norm in x = (p_x, p_y, B phi)): h = beta gamma eta <= 1/2 puts x* within
    t* <= 2 eta of x0 (the iterate before the last step), so within eta of the answer,
    and no other solution within t** = (1 + sqrt(1 - 2h)) / (beta gamma) of x0 (R =
    min(t**, BOTTOM_RADIUS_CAP), where gamma holds). Another solution is then >= R - t*
    from x* and |x* - previous| <= dist + sqrt(3) eta: 2 dist + 6 eta < R proves x* the
    nearest. (Until issue 14: h <= 1/4 and R = 1 / (beta gamma), up to half as large.)"""
    with numpy.errstate(invalid="ignore", over="ignore", divide="ignore"):
        h = beta_gamma * eta
        radius = (1.0 + numpy.sqrt(numpy.maximum(1.0 - 2.0 * h, 0.0))) / beta_gamma
        radius = numpy.minimum(radius, kin.BOTTOM_RADIUS_CAP)
        ok = (h <= 0.5) & (eta <= kin.BOTTOM_STEP_CAP) & (beta_gamma > 0.0)
        return ok & (2.0 * dist + 6.0 * eta < radius)


def dedupe(kin, pose, verdict):
    """Slots polished onto one pose count once (the first kept; certified wins)."""
    for i in range(1, pose.shape[-2]):
        for j in range(i):
            dp = numpy.abs(pose[..., i, :] - pose[..., j, :])
            dp[..., 2] = numpy.abs(wrap(pose[..., i, 2] - pose[..., j, 2]))
            same = (dp < kin.DEDUPE_TOL).all(-1) & (verdict[..., i] > 0) & (verdict[..., j] > 0)
            upgrade = same & (verdict[..., i] == CERTIFIED) & (verdict[..., j] == UNCERTAIN)
            pose[..., j, :][upgrade] = pose[..., i, :][upgrade]
            verdict[..., j][upgrade] = CERTIFIED
            verdict[..., i][same] = NOT_A_SOLUTION


def bottom_fk_all(kin, d):
    """Every real assembly mode of the bottom module.

    d: (..., 3). Returns (poses (..., m, 3), valid (..., m) bool, status (...)):
    m = POLY_DEGREE + 1 candidate slots (the last for a root at phi = pi), the real
    roots polished by Newton, certified and deduplicated; invalid slots hold NaN.
    SINGULAR where a real root could not be certified (listing the others would
    present an incomplete set as complete), UNREACHABLE where there is none.
    """
    pose, verdict, status, leg, limit = bottom_candidates(kin, rows(d, "d", 3, "bottom_fk_all"))
    flag(status, leg, limit, (verdict == UNCERTAIN).any(-1), SINGULAR)
    flag(status, leg, limit, ~(verdict == CERTIFIED).any(-1), UNREACHABLE)
    valid = (verdict == CERTIFIED) & (status == OK)[..., None]
    pose[~valid] = numpy.nan
    return pose, valid, status


def bottom_candidates(kin, d):
    """Polished roots of the polynomial: (pose (..., m, 3), verdict (..., m), status, ...)."""
    status, leg, limit = check_sliders(kin, d)
    # Rows already failed (NaN, or beyond a stroke: 1e308 would overflow the polynomial).
    safe = numpy.where((status == OK)[..., None], d, 0.0)
    coeffs, content = kin.bottom_poly(safe)
    degenerate = (
        numpy.abs(content[..., 0]) <= kin.SINGULAR_TOL * (1.0 + numpy.abs(safe).max(-1)) ** 2
    )
    flag(status, leg, limit, degenerate, SINGULAR)
    t = real_roots(coeffs, kin.ROOT_IMAG_TOL)
    pose = numpy.full(t.shape + (3,), numpy.nan)
    verdict = numpy.zeros(t.shape, dtype=int)
    valid = (numpy.isfinite(t) | numpy.isinf(t)) & (status == OK)[..., None]
    # Only the real roots go on: back-substitution, Newton polish, verdict.
    dv = numpy.broadcast_to(safe[..., None, :], t.shape + (3,))[valid]
    tv = t[valid]
    at_pi = numpy.isinf(tv)  # leading coefficient 0: phi = pi, p found by Newton
    tt = numpy.where(at_pi, 0.0, tv)
    num, den = kin.bottom_from_t(dv, tt[:, None])
    with numpy.errstate(divide="ignore", invalid="ignore"):
        p = numpy.where(at_pi[:, None], 0.0, num / den)
    cand = numpy.column_stack([p, numpy.where(at_pi, math.pi, 2.0 * numpy.arctan(tt))])
    good = numpy.isfinite(cand).all(-1)
    cand, v, _, _ = polish_bottom(kin, dv, numpy.where(good[:, None], cand, 0.0))
    pose[valid] = cand
    verdict[valid] = numpy.where(good, v, NOT_A_SOLUTION)
    dedupe(kin, pose, verdict)
    return pose, verdict, status, leg, limit


def bottom_working_mode(kin, d, pose):
    """(..., m) bool: docs/conventions.md's rules 1-3 for candidate poses of sliders d."""
    side, det_a, offset = kin.bottom_mode_terms(d, pose)
    rule1 = (side * kin.ROD_SIDES > 0.0).all(-1)
    rule2 = det_a[..., 0] * kin.HOME_DET_A_SIGN > 0.0
    rule3 = (offset * kin.RAIL_INSIDE_SIGN > 0.0).all(-1)
    return rule1 & rule2 & rule3


def bottom_distance(kin, a, b):
    """docs/conventions.md's pose metric |dp|^2 + (|b| dphi)^2, angles wrapped."""
    dp = a[..., :2] - b[..., :2]
    dphi = wrap(a[..., 2] - b[..., 2])
    return (dp**2).sum(-1) + (kin.METRIC_B * dphi) ** 2


def pick(cands, valid, score):
    score = numpy.where(valid, score, numpy.inf)
    best = numpy.argmin(score, axis=-1)
    return numpy.take_along_axis(cands, best[..., None, None], -2)[..., 0, :]


def bottom_fk(kin, d, previous=None):
    """Bottom pose (..., 3) of sliders d (..., 3).

    previous=None: the working mode of docs/conventions.md (rules 1-3; if more than one candidate
    satisfies them, the one nearest home). previous (..., 3): the real assembly mode
    nearest to it by docs/conventions.md's metric. SINGULAR where an uncertain candidate (not
    certified by the polish) would have been chosen.
    """
    d = rows(d, "d", 3, "bottom_fk")
    previous = rows(previous, "previous", 3, "bottom_fk", optional=True)
    if previous is None:
        return bottom_global(kin, d, kin.HOME_POSE[:3], None)
    status, leg, limit = check_sliders(kin, d)
    bad = ~previous_ok(
        previous, kin.PREVIOUS_LENGTH_MAX, kin.PREVIOUS_LENGTH_MAX, kin.PREVIOUS_ANGLE_MAX
    )
    flag(status, leg, limit, bad, BAD_INPUT)
    ref = numpy.where(bad[..., None], 0.0, previous)  # its rows failed: no overflow below
    tracked, verdict, eta, beta_gamma = bottom_tracked(kin, d, ref, status)
    # Fast path, provably the global answer (nearest_proved).
    with numpy.errstate(invalid="ignore", over="ignore"):  # a diverged iterate: not near
        dist = numpy.sqrt(bottom_distance(kin, tracked, ref))
    near = nearest_proved(kin, dist, eta, beta_gamma)
    fast = (verdict != NOT_A_SOLUTION) & near & (status == OK)
    if fast.all():
        return finish(tracked, status, leg, limit)
    slow = bottom_global(kin, d, ref[..., None, :], (tracked, verdict))
    first = fast | (status != OK)  # the fast path's answer, or a failure found before it
    return Result(
        numpy.where(fast[..., None], tracked, slow.value),
        *(numpy.where(first, f, s) for f, s in zip((status, leg, limit), slow[1:], strict=True)),
    )


def bottom_tracked(kin, d, ref, status):
    """Newton from previous on the loop closures: (pose, verdict, eta, beta_gamma)."""
    failed = (status != OK)[..., None]  # NaN, or beyond a stroke (1e308 would overflow)
    safe_d = numpy.where(failed | ~numpy.isfinite(d), 0.0, d)
    start = numpy.where(numpy.isfinite(ref), ref, 0.0)
    # Beyond POSE_ANGLE_MAX Newton starts from phi wrapped, as the C does (libm's exact
    # argument reduction is slow on a Cortex-M4F; the distances wrap anyway).
    phi = start[..., 2]
    start[..., 2] = numpy.where(numpy.abs(phi) > kin.POSE_ANGLE_MAX, wrap(phi), phi)
    shape = numpy.broadcast_shapes(safe_d.shape, start.shape)
    pose, verdict, eta, beta_gamma = polish_bottom(
        kin,
        numpy.broadcast_to(safe_d, shape).reshape(-1, 3),
        numpy.broadcast_to(start, shape).reshape(-1, 3).copy(),
        kin.BOTTOM_TRACK_STEPS,
    )
    verdict = numpy.where((status == OK).ravel(), verdict, NOT_A_SOLUTION)
    rows = shape[:-1]
    return pose.reshape(shape), verdict.reshape(rows), eta.reshape(rows), beta_gamma.reshape(rows)


def bottom_global(kin, d, ref, tracked):
    """The choice among every polished root (and the tracked candidate, if given)."""
    cands, verdict, status, leg, limit = bottom_candidates(kin, d)
    if tracked is not None:
        flag(status, leg, limit, ~numpy.isfinite(ref).all(-1)[..., 0], BAD_INPUT)
        cands = numpy.concatenate([cands, tracked[0][..., None, :]], -2)
        verdict = numpy.concatenate([verdict, tracked[1][..., None]], -1)
        dedupe(kin, cands, verdict)
    # Rows already failed (NaN, or beyond a stroke) carry zeros: 1e308 would overflow the
    # mode test's terms, as in bottom_candidates.
    failed = (status != OK)[..., None] | ~numpy.isfinite(d)
    dm = numpy.broadcast_to(numpy.where(failed, 0.0, d)[..., None, :], cands.shape)
    safe = numpy.where((verdict > 0)[..., None], cands, 0.0)
    usable = verdict > 0
    if tracked is None:
        usable = usable & bottom_working_mode(kin, dm, safe)
    score = bottom_distance(kin, safe, ref)
    best = numpy.where(usable & (verdict == CERTIFIED), score, numpy.inf).min(-1)
    doubt = numpy.where(usable & (verdict == UNCERTAIN), score, numpy.inf).min(-1)
    flag(status, leg, limit, numpy.isfinite(doubt) & (doubt <= best), SINGULAR)
    flag(status, leg, limit, ~(verdict > 0).any(-1), UNREACHABLE)
    flag(status, leg, limit, ~numpy.isfinite(best), WRONG_MODE)
    pose = pick(safe, usable & (verdict == CERTIFIED), score)
    return finish(pose, status, leg, limit)
