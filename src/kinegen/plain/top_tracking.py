"""The top FK's tracking fast path: Newton from the previous state, certified.

A row is certified only where the answer provably is the global one, the mode nearest
the previous pose among all (docs/top_fk.md, "Tracking").

Solvers take the generated module first (``kin``; see kinegen.plain).
"""

import math

import numpy

from .ik import top_ik_full
from .linalg3 import EPS, inv_norm3, solve3
from .results import OK
from .top_global import top_principal_branch
from .top_terms import top_distance, top_pose6_principal, top_previous_ok

# The tracking certificate's constants (the C backend's TOP_NOISE, TOP_POSE_PER_RAD):
# D's rounding error is below EPS TOP_NOISE (measured at most 5.3 EPS x the scale in
# float over 200,000 random joint sets: 16 keeps a factor 3);
# a joint change eta moves the pose by at most TOP_POSE_PER_RAD L_2_MAX eta in the
# metric (each S joint by <= 2 L_2_MAX eta; the 120-degree platform then by |dq| <= 2
# L_2_MAX eta and r_c |dpsi| <= 6 x that for |psi_y| <= pi/3; a factor 2 in hand; a
# platform whose joints pin it less well scales the factor: the generated module's
# TOP_POSE_PER_RAD, from derivation/constants.top_pose_per_rad).
TOP_NOISE = 16.0  # x TOP_RESIDUAL_SCALE


def top_gamma(m12, m13, m23):
    """A Lipschitz constant of J = dD/dtheta_i2 (inf-norm) from the pair forms (C: top_gamma).

    D_ij = v_i^T M v_j: its second derivatives are bounded by |M[1:, 0]| + s, s and
    |M[0, 1:]| + s (s: the spectral norm of M[1:, 1:]); a row of J changes by at most
    |H_ii| + 2 |H_ij| + |H_jj| per unit of ||dtheta||_inf."""
    worst = 0.0
    for M in (m12, m13, m23):
        sub = M[..., 1:, 1:]
        f2 = (sub**2).sum((-1, -2))
        dt = sub[..., 0, 0] * sub[..., 1, 1] - sub[..., 0, 1] * sub[..., 1, 0]
        sigma = numpy.sqrt(0.5 * (f2 + numpy.sqrt(numpy.maximum(f2 * f2 - 4.0 * dt * dt, 0.0))))
        col = numpy.hypot(M[..., 1, 0], M[..., 2, 0])
        row = numpy.hypot(M[..., 0, 1], M[..., 0, 2])
        worst = numpy.maximum(worst, (col + row + 4.0 * sigma) * (1.0 + 1e-6))
    return worst


def top_tracked(kin, theta1, previous):
    """The tracking fast path for rows (n, 3): (pose6, certified, cos_tilt, link_c).

    Newton from the passive angles of the previous pose, certified a posteriori; a row
    is certified only where the answer provably is the global one, the mode nearest
    previous among all (docs/top_fk.md, "Tracking"). The Kantorovich test in theta2,
    inf-norm, on the last step, as the C's top_tracked: beta = ||J^-1||, eta = ||step||
    + beta EPS TOP_NOISE, gamma = _top_gamma, h = beta gamma eta. h <= 1/2 proves (Ortega
    and Rheinboldt 12.6.2) a root x* within eta of the returned iterate and no other
    within R = 2 sqrt(1 - 2h) / (beta gamma) of x* (capped at pi / 2). Any other mode
    differs in some leg by >= R, its S joint by >= 2 L_2_MIN sin(R / 2), so its pose by
    >= L_2_MIN sin(R / 2) in the metric (an S joint moves by at most twice the metric's
    distance); 2 (d0 + e) < L_2_MIN sin(R / 2), d0 the distance from previous, e =
    TOP_POSE_PER_RAD L_2_MAX eta, leaves no other mode nearer. (Until the C took it,
    this was h <= 1/4 and R = 1 / (beta gamma) - eta: the same proof, a smaller radius.)
    """
    n = theta1.shape[0]
    inside = (theta1 >= kin.THETA_MIN) & (theta1 <= kin.THETA_MAX)
    ok = numpy.isfinite(theta1).all(-1) & inside.all(-1)
    ok &= top_previous_ok(kin, previous)
    safe_prev = numpy.where(ok[:, None], previous, kin.HOME_POSE[3:])
    prev_ik = top_ik_full(kin, safe_prev)
    ok &= prev_ik.status == OK
    th1 = numpy.where(ok[:, None], theta1, kin.HOME_ACTUATORS[3:])
    theta2 = numpy.where(ok[:, None], prev_ik.value[:, 3:], kin.HOME_THETA2)
    done = ~ok
    J = numpy.broadcast_to(numpy.eye(3), (n, 3, 3)).copy()
    step = numpy.zeros((n, 3))
    for _ in range(kin.TRACK_STEPS):
        live = numpy.flatnonzero(~done)
        if live.size == 0:
            break
        D, J[live], _ = kin.top_constraints(th1[live], theta2[live])
        s = solve3(J[live], D)
        bad = ~numpy.isfinite(s).all(-1)
        ok[live[bad]] = False
        s = numpy.where(bad[:, None], 0.0, s)
        theta2[live] -= s
        step[live] = s
        done[live] |= bad | (numpy.abs(s).max(-1) <= kin.TOP_TRACK_TOL)
    c1, s1 = numpy.cos(th1), numpy.sin(th1)
    gamma = top_gamma(*kin.top_pair_forms(c1, s1))
    beta = inv_norm3(J)
    noise = TOP_NOISE * kin.TOP_RESIDUAL_SCALE
    with numpy.errstate(invalid="ignore", over="ignore", divide="ignore"):
        eta = numpy.abs(step).max(-1) + beta * EPS * noise
        h = beta * gamma * eta
        ok &= h <= 0.5
        radius = 2.0 * numpy.sqrt(numpy.maximum(1.0 - 2.0 * h, 0.0)) / (beta * gamma)
        radius = numpy.minimum(radius, math.pi / 2)
    trig = (c1, s1, numpy.cos(theta2), numpy.sin(theta2))
    pose6, _, _, cos_tilt, link_c, _ = kin.top_fk_terms(*trig)
    pose6 = top_principal_branch(pose6)
    ok &= numpy.isfinite(pose6).all(-1) & (numpy.abs(pose6[:, 4]) <= math.pi / 3)
    prev6 = top_pose6_principal(kin, safe_prev)
    with numpy.errstate(invalid="ignore"):
        d0 = numpy.sqrt(top_distance(kin, pose6, prev6))
        e = kin.TOP_POSE_PER_RAD * kin.L_2_MAX * eta
        ok &= 2.0 * (d0 + e) < kin.L_2_MIN * numpy.sin(0.5 * radius)
    return pose6, ok, cos_tilt, link_c
