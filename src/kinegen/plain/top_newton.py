"""Local forward kinematics of the top module: Newton on Eq. 25 from a seed.

The seed is given (a previous state) or estimated from home to second order, with a
continuation from home where Newton lands outside the working mode.

Solvers take the generated module first (``kin``; see kinegen.plain).
"""

import numpy

from kinegen.arrays import rows

from .linalg3 import solve3
from .results import (
    BAD_INPUT,
    JOINT_LIMIT,
    LIMIT_ACTIVE_ANGLE,
    NO_CONVERGENCE,
    OK,
    SINGULAR,
    flag,
    flag_legs,
    new_status,
)
from .top_terms import top_terms


def newton_top(kin, theta1, theta2, max_iter=None):
    """Eq. 25 on theta_i2 for (n, 3) rows; returns (theta2, converged, singular, iterations).

    A row has converged once the step it just took predicts a next step below
    NEWTON_STEP_TOL (ratio test: |s_k|^2 / |s_k-1|, an overestimate while convergence is
    quadratic, right when it is linear) and its previous step was below NEWTON_NEAR
    (contracting near a root; far from one a huge step would vouch for any next step).
    It then leaves the active set, so the cost follows the rows still iterating. This
    saves the one or two steps "one more step after a step below tol" spent on the
    rounding floor.
    """
    max_iter = kin.NEWTON_MAX_ITER if max_iter is None else max_iter
    theta2 = theta2.copy()
    n = theta2.shape[0]
    # Each row's previous step (max norm); before the first, the tolerance itself: a
    # first step converges only when it is below the tolerance.
    last = numpy.full(n, kin.NEWTON_STEP_TOL)
    finished = numpy.zeros(n, dtype=bool)
    singular = numpy.zeros(n, dtype=bool)
    active = numpy.arange(n)
    iters = 0
    for iters in range(1, max_iter + 1):  # noqa: B007 (returned: the iterations run)
        if active.size == 0:
            break
        D, J, det = kin.top_constraints(theta1[active], theta2[active])
        scale = numpy.abs(J).max((-1, -2)) ** 3
        sing = numpy.abs(det[:, 0]) <= kin.SINGULAR_TOL * scale
        step = numpy.where(sing[:, None], 0.0, solve3(J, D))
        theta2[active] -= step
        singular[active[sing]] = True
        size = numpy.abs(step).max(-1)
        prev = last[active]
        converged = (prev <= kin.NEWTON_NEAR) & (size * size <= kin.NEWTON_STEP_TOL * prev) & ~sing
        finished[active[converged]] = True
        last[active] = size
        active = active[~(finished[active] | singular[active])]
    return theta2, finished, singular & ~finished, iters


def estimate_seed(kin, theta1):
    """Passive angles seeding Newton when no previous state is given.

    The pose is estimated to second order from home,
    pose_m ~ home_m + J_mk dtheta_k + H_mkl dtheta_k dtheta_l / 2 (median error 0.45 mm
    over the test workspace against 3.8 mm to first order: about half a Newton iteration
    less), and its passive angles come from the closed-form IK; where that estimate is out of
    reach, the level platform (q = (0, 0, q_z), no tilt) gives cos(theta_i2)
    (the kernel top_level_seed) with the S joint above the knee.
    """
    delta = theta1 - kin.HOME_ACTUATORS[3:]
    second = numpy.einsum("mkl,...k,...l->...m", kin.HOME_TOP_HESSIAN, delta, delta)
    guess = kin.HOME_POSE[3:] + delta @ kin.HOME_TOP_JACOBIAN.T + 0.5 * second
    k1, k2, elev, _, _ = kin.top_ik_terms(guess)
    from_ik = -numpy.arccos(numpy.clip(k2, -1.0, 1.0)) - elev
    c2 = kin.top_level_seed(theta1).cos2
    level = -numpy.arccos(numpy.clip(c2, -1.0, 1.0))
    ok = ((numpy.abs(k1) <= 1.0) & (numpy.abs(k2) <= 1.0)).all(-1, keepdims=True)
    return numpy.where(ok, from_ik, level)


def top_solve(kin, theta1, seed, max_iter=None):
    theta2, converged, singular, _ = newton_top(kin, theta1, seed, max_iter)
    mode = converged & ~singular & top_terms(kin, theta1, theta2)[1]
    return theta2, converged, singular, mode


def continuation(kin, theta1, rows):
    """Newton along theta_1(s) = home + s (theta_1 - home), s = 1/K .. 1, from home."""
    start = kin.HOME_ACTUATORS[3:]
    theta2 = numpy.broadcast_to(kin.HOME_THETA2, theta1[rows].shape).copy()
    for s in numpy.linspace(0.0, 1.0, kin.CONTINUATION_STEPS + 1)[1:]:
        theta2 = newton_top(kin, start + s * (theta1[rows] - start), theta2)[0]
    return theta2


def top_fk_joints(kin, theta1, seed=None):
    """Passive angles theta_i2 (..., 3) by Newton (Eq. 25) from ``seed``.

    seed given: at most NEWTON_SEEDED_MAX_ITER iterations. seed None: ``estimate_seed``,
    and where Newton lands outside the working mode, a continuation from home.
    Returns (theta1, theta2, status, leg, limit).
    """
    theta1 = rows(theta1, "theta1", 3, "top_fk_joints")
    seed = rows(seed, "seed", 3, "top_fk_joints", optional=True)
    batch = theta1.shape[:-1]
    status, leg, limit = new_status(batch)
    flag(status, leg, limit, ~numpy.isfinite(theta1).all(-1), BAD_INPUT)
    out = (theta1 < kin.THETA_MIN) | (theta1 > kin.THETA_MAX)
    flag_legs(status, leg, limit, out, JOINT_LIMIT, LIMIT_ACTIVE_ANGLE)
    safe1 = numpy.where(numpy.isfinite(theta1), theta1, kin.HOME_ACTUATORS[3:]).reshape(-1, 3)
    given = seed is not None
    if given:
        seed = numpy.broadcast_to(seed, batch + (3,))
        theta2 = numpy.array(seed, dtype=float).reshape(-1, 3)
    else:
        theta2 = estimate_seed(kin, safe1)
    with numpy.errstate(invalid="ignore"):
        bad_seed = ~(numpy.abs(theta2) <= kin.SEED_ANGLE_MAX).all(-1)  # NaN fails too
    flag(status, leg, limit, bad_seed.reshape(batch), BAD_INPUT)
    theta2 = numpy.where(bad_seed[:, None], kin.HOME_THETA2, theta2)
    cap = kin.NEWTON_SEEDED_MAX_ITER if given else kin.NEWTON_MAX_ITER
    theta2, converged, singular, mode = top_solve(kin, safe1, theta2, cap)
    retry = ~mode & (status.ravel() == OK)
    if not given and retry.any():
        seed2 = continuation(kin, safe1, retry)
        theta2[retry], converged[retry], singular[retry], _ = top_solve(kin, safe1[retry], seed2)
    flag(status, leg, limit, singular.reshape(batch), SINGULAR)
    flag(status, leg, limit, ~converged.reshape(batch), NO_CONVERGENCE)
    return safe1.reshape(batch + (3,)), theta2.reshape(batch + (3,)), status, leg, limit
