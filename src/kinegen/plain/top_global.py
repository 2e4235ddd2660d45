"""Global forward kinematics of the top 3-RRS module: the numerics around the kernels.

The derivation (derivation/top.py) gives, per theta_i1, the biquadratics
W_i W_j D_ij = sum E_ij[a, b] x_i^a x_j^b in x_i = tan((theta_i2 - OFFSET) / 2) and
R(x2, x3) = Res_x1(D_12, D_13) as a 5x5 coefficient array. What is left here is plain
numerics: the second resultant P(x2) = Res_x3(R, D_23) from its values at the 17th
roots of unity (6x6 complex Sylvester determinants, conjugate symmetry, one DFT: well
conditioned where the roots lie, near the unit circle), the back-substitution of the
other two angles from the bilinear forms D_ij = v_i^T M_ij v_j, v = (1, cos, sin), and
deduplication. Inlined into the generated NumPy module; imports only math and numpy.
"""

import math

import numpy

TOP_POINTS = 17  # degree 16 + 1: the 6x6 Sylvester matrix has degree <= 16 in x2


def top_resultant_coefficients(R, Q, n=TOP_POINTS):
    """Coefficients (..., n), highest power first, of P(x) = Res_y(R(x, y), Q(x, y)).

    R: (..., 5, 5), R[m, k] the coefficient of x^m y^k (degree 4 in y); Q: (..., 3, 3),
    Q[b, c] of x^b y^c (degree 2 in y). P has degree <= 2 * 4 + 4 * 2 = 16 < n, so its
    values at the n-th roots of unity determine it exactly (no aliasing). Only the first
    n // 2 + 1 points are evaluated: P has real coefficients, P(conj z) = conj P(z).
    Each input is scaled by its largest entry first (the roots do not change).
    """
    R = R / numpy.abs(R).max((-1, -2), keepdims=True)
    Q = Q / numpy.abs(Q).max((-1, -2), keepdims=True)
    half = n // 2 + 1
    z = numpy.exp(2j * math.pi * numpy.arange(half) / n)
    r = numpy.einsum("...mk,hm->...hk", R, z[:, None] ** numpy.arange(5))
    q = numpy.einsum("...bc,hb->...hc", Q, z[:, None] ** numpy.arange(3))
    syl = numpy.zeros(r.shape[:-1] + (6, 6), dtype=complex)
    for i in range(2):  # deg_y Q = 2 shifted rows of R, highest power of y first
        syl[..., i, i : i + 5] = r[..., ::-1]
    for i in range(4):  # deg_y R = 4 shifted rows of Q
        syl[..., 2 + i, i : i + 3] = q[..., ::-1]
    vals = numpy.linalg.det(syl)
    full = numpy.concatenate([vals, numpy.conj(vals[..., 1 : n - half + 1][..., ::-1])], -1)
    coeffs = numpy.fft.fft(full, axis=-1).real / n  # vals_k = sum_m c_m z_k^m
    return coeffs[..., ::-1]


def top_linear_trig_roots(a, b, c):
    """Both angles theta with a cos(theta) + b sin(theta) + c = 0, (..., 2).

    atan2(b, a) -/+ acos(-c / hypot(a, b)); the argument is clipped to [-1, 1] (a real
    root of P makes it so up to rounding; a tangency gives the double angle twice).
    """
    base = numpy.arctan2(b, a)
    with numpy.errstate(divide="ignore", invalid="ignore"):
        arg = numpy.clip(-c / numpy.hypot(a, b), -1.0, 1.0)
    half = numpy.arccos(numpy.where(numpy.isfinite(arg), arg, 1.0))
    return numpy.stack([base - half, base + half], -1)


def top_trig_vector(theta):
    """v = (1, cos(theta), sin(theta)), (..., 3)."""
    return numpy.stack([numpy.ones_like(theta), numpy.cos(theta), numpy.sin(theta)], -1)


def top_back_substitute(theta22, M12, M13, M23):
    """(theta_12, theta_22, theta_32) candidates (..., 4, 3) and their |D_13| (..., 4).

    D_23 = (v_2^T M_23) v_3 = 0 gives two theta_32, D_12 = (M_12 v_2) . v_1 = 0 two
    theta_12: the four pairs, each with |D_13| = |v_1^T M_13 v_3|. For a simple real
    root of P one pair closes D_13; where two modes share (nearly) one theta_22, P has
    a (nearly) double root and two pairs do, so the caller keeps every pair whose
    |D_13| is small. Matrices broadcast against theta22 with two trailing axes.
    """
    v2 = top_trig_vector(theta22)
    row = numpy.einsum("...i,...ij->...j", v2, M23)
    col = numpy.einsum("...ij,...j->...i", M12, v2)
    th3 = top_linear_trig_roots(row[..., 1], row[..., 2], row[..., 0])  # (..., 2)
    th1 = top_linear_trig_roots(col[..., 1], col[..., 2], col[..., 0])
    v1, v3 = top_trig_vector(th1), top_trig_vector(th3)  # (..., 2, 3)
    d13 = numpy.einsum("...ai,...ij,...bj->...ab", v1, M13, v3)  # (..., 2, 2)
    t1 = numpy.repeat(th1, 2, -1)  # pairs (0, 0), (0, 1), (1, 0), (1, 1)
    t3 = numpy.tile(th3, 2)
    t2 = numpy.broadcast_to(theta22[..., None], t1.shape)
    flat = numpy.abs(d13).reshape(d13.shape[:-2] + (4,))
    return numpy.stack([t1, t2, t3], -1), numpy.where(numpy.isfinite(flat), flat, numpy.inf)


def top_dedupe(theta2, valid, tol, window=4):
    """valid with the repeats of a mode cleared: (..., K, 3) angles, (..., K) valid.

    Sorted by theta_12 (invalid slots last), copies of one mode (all within tol, wrapped)
    are neighbours; each valid slot equal to one of the ``window`` valid slots before it
    is a repeat. K log K per row instead of K^2 pairs; distinct modes whose theta_12
    agree within tol would need more than ``window`` to interleave with the copies.
    """
    key = numpy.where(valid, theta2[..., 0], numpy.inf)
    order = numpy.argsort(key, axis=-1, kind="stable")
    th = numpy.take_along_axis(theta2, order[..., None], -2)
    ok = numpy.take_along_axis(valid, order, -1)
    repeat = numpy.zeros_like(ok)
    for w in range(1, min(window, th.shape[-2] - 1) + 1):
        diff = (th[..., w:, :] - th[..., :-w, :] + math.pi) % (2 * math.pi) - math.pi
        same = (numpy.abs(diff) < tol).all(-1) & ok[..., :-w] & ok[..., w:]
        repeat[..., w:] |= same
    out = numpy.empty_like(valid)
    numpy.put_along_axis(out, order, ok & ~repeat, -1)
    return out


def top_principal_branch(pose6):
    """(q, psi) with psi_z on its principal branch |psi_z| <= pi/2 (docs/conventions.md rule 3).

    R_x(a + pi) R_y(pi - b) R_z(c + pi) = R_x(a) R_y(b) R_z(c): where |psi_z| > pi/2
    the other Euler triple of the same rotation is returned, angles wrapped.
    """
    out = numpy.array(pose6, dtype=float, copy=True)
    flip = numpy.abs(out[..., 5]) > math.pi / 2
    alt = out[..., 3:] + numpy.array([math.pi, 0.0, math.pi])
    alt[..., 1] = math.pi - out[..., 4]
    alt = (alt + math.pi) % (2 * math.pi) - math.pi
    out[..., 3:] = numpy.where(flip[..., None], alt, out[..., 3:])
    return out
