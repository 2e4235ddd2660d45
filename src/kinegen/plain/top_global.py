"""Global forward kinematics of the top 3-RRS module: the numerics around the kernels.

The derivation (derivation/top.py) gives, per theta_i1, the biquadratics
W_i W_j D_ij = sum E_ij[a, b] x_i^a x_j^b in x_i = tan((theta_i2 - OFFSET) / 2) and
R(x2, x3) = Res_x1(D_12, D_13) as a 5x5 coefficient array. What is left here is plain
numerics: the second resultant P(x2) = Res_x3(R, D_23) from its values at the 17th
roots of unity (6x6 complex Sylvester determinants, conjugate symmetry, one DFT: well
conditioned where the roots lie, near the unit circle), the back-substitution of the
other two angles from the bilinear forms D_ij = v_i^T M_ij v_j, v = (1, cos, sin), and
deduplication. Used by plain.top_fk; imports only math and numpy.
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
    # r[..., h, k] = sum_m R[m, k] z_h^m: real matmuls with the real and imaginary parts.
    zr, zq = z[:, None] ** numpy.arange(5), z[:, None] ** numpy.arange(3)
    r = numpy.matmul(zr.real, R) + 1j * numpy.matmul(zr.imag, R)
    q = numpy.matmul(zq.real, Q) + 1j * numpy.matmul(zq.imag, Q)
    vals = top_sylvester_quartic_quadratic(numpy.moveaxis(r, -1, 0), numpy.moveaxis(q, -1, 0))
    full = numpy.concatenate([vals, numpy.conj(vals[..., 1 : n - half + 1][..., ::-1])], -1)
    coeffs = numpy.fft.fft(full, axis=-1).real / n  # vals_k = sum_m c_m z_k^m
    return coeffs[..., ::-1]


def top_sylvester_quartic_quadratic(r, q):
    """Res_y(r_0 + ... + r_4 y^4, q_0 + q_1 y + q_2 y^2): r (5, ...), q (3, ...).

    The 6x6 Sylvester determinant expanded (SymPy's resultant), a quadratic form in r
    with coefficients homogeneous of degree 4 in q: every term is bounded by
    4 |r|^2 |q|^4, so the absolute error is a few ulps of that scale, as an LU
    determinant's; no pivot, no division, a fifth of the LAPACK cost on 6x6 batches.
    """
    r0, r1, r2, r3, r4 = r
    p, s, t = q  # q_0, q_1, q_2
    pt, s2 = p * t, s * s
    u = 2.0 * pt - s2
    v = s * (3.0 * pt - s2)
    t2, p2 = t * t, p * p
    # Grouped by powers of p and t: (t^2 r_0 - ...)(...) would need the roots of q.
    a = (
        t2 * (t2 * r0 - s * t * r1 - u * r2)
        + t * v * r3
        + (2.0 * pt * pt - 4.0 * s2 * pt + s2 * s2) * r4
    )
    b = p * (t2 * (t * r1 - s * r2) - t * u * r3 + v * r4)
    c = p2 * (t2 * r2 - s * t * r3 - u * r4)
    d = p2 * p * (t * r3 - s * r4)
    return r0 * a + r1 * b + r2 * c + r3 * d + p2 * p2 * r4 * r4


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


def top_back_substitute(theta22, M12, M13, M23):
    """(theta_12, theta_22, theta_32) candidates (..., 4, 3) and their |D_13| (..., 4).

    D_23 = (v_2^T M_23) v_3 = 0 gives two theta_32, D_12 = (M_12 v_2) . v_1 = 0 two
    theta_12: the four pairs, each with |D_13| = |v_1^T M_13 v_3|. For a simple real
    root of P one pair closes D_13; where two modes share (nearly) one theta_22, P has
    a (nearly) double root and two pairs do, so the caller keeps every pair whose
    |D_13| is small. Matrices broadcast against theta22 with two trailing axes.
    """
    c2, s2 = numpy.cos(theta22)[..., None], numpy.sin(theta22)[..., None]
    row = M23[..., 0, :] + c2 * M23[..., 1, :] + s2 * M23[..., 2, :]  # v_2^T M_23
    col = M12[..., :, 0] + c2 * M12[..., :, 1] + s2 * M12[..., :, 2]  # M_12 v_2
    th3 = top_linear_trig_roots(row[..., 1], row[..., 2], row[..., 0])  # (..., 2)
    th1 = top_linear_trig_roots(col[..., 1], col[..., 2], col[..., 0])
    c3, s3 = numpy.cos(th3)[..., None], numpy.sin(th3)[..., None]  # (..., 2, 1)
    M = M13[..., None, :, :]
    u = M[..., :, 0] + c3 * M[..., :, 1] + s3 * M[..., :, 2]  # M_13 v_3: (..., 2 [b], 3)
    c1, s1 = numpy.cos(th1)[..., :, None], numpy.sin(th1)[..., :, None]  # (..., 2 [a], 1)
    u = u[..., None, :, :]
    d13 = u[..., 0] + c1 * u[..., 1] + s1 * u[..., 2]  # (..., 2 [a], 2 [b])
    t1 = numpy.repeat(th1, 2, -1)  # pairs (0, 0), (0, 1), (1, 0), (1, 1)
    t3 = numpy.tile(th3, 2)
    t2 = numpy.broadcast_to(theta22[..., None], t1.shape)
    flat = numpy.abs(d13).reshape(d13.shape[:-2] + (4,))
    return numpy.stack([t1, t2, t3], -1), numpy.where(numpy.isfinite(flat), flat, numpy.inf)


def top_solve3(J, b, det):
    """x = J^-1 b, max |x| and max |b| for (K, 3, 3) J with determinant det (K,).

    Cramer's rule on the columns; where J has the loop closures' zero pattern (D_ij
    involves legs i and j only: J[0, 2] = J[1, 1] = J[2, 0] = 0) the cofactors shrink
    to products. inf or NaN where det = 0 (the caller's tests then fail).
    """
    j = [[J[:, r, c] for c in range(3)] for r in range(3)]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    if not (j[0][2].any() or j[1][1].any() or j[2][0].any()):
        a, bb, c, d, e, f = j[0][0], j[0][1], j[1][0], j[1][2], j[2][1], j[2][2]
        x0 = bb * (d * b2 - f * b1) - d * e * b0
        x1 = a * (f * b1 - d * b2) - c * f * b0
        x2 = c * (e * b0 - bb * b2) - a * e * b1
    else:
        m = [[j[(r + 1) % 3][(c + 1) % 3] * j[(r + 2) % 3][(c + 2) % 3]
              - j[(r + 1) % 3][(c + 2) % 3] * j[(r + 2) % 3][(c + 1) % 3] for c in range(3)]
             for r in range(3)]  # fmt: skip
        x0 = m[0][0] * b0 + m[1][0] * b1 + m[2][0] * b2
        x1 = m[0][1] * b0 + m[1][1] * b1 + m[2][1] * b2
        x2 = m[0][2] * b0 + m[1][2] * b1 + m[2][2] * b2
    with numpy.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        x0, x1, x2 = x0 * inv, x1 * inv, x2 * inv
        size = numpy.maximum(numpy.maximum(numpy.abs(x0), numpy.abs(x1)), numpy.abs(x2))
    res = numpy.maximum(numpy.maximum(numpy.abs(b0), numpy.abs(b1)), numpy.abs(b2))
    return numpy.stack([x0, x1, x2], -1), size, res


def top_polish(constraints, cos1, sin1, theta2, max_evals, residual_tol, accuracy_tol, max_step):
    """Newton on D(theta2) = 0 from K starts (K, 3): (theta2, residual, accuracy, ok).

    constraints(cos1, sin1, cos2, sin2) -> (D (K, 3), J (K, 3, 3), det (K, 1)), the
    derived kernel. At each iterate: residual = max |D|, accuracy = max |J^-1 D| (the
    step, the first-order error of the iterate). A start is accepted at the first
    iterate with residual <= residual_tol and accuracy <= accuracy_tol, and the step is
    taken (its residual and accuracy, of the iterate before it, overstate the error of
    what is returned). A step longer than max_step (rad) is shortened to it: near a
    fold of the back-substitution (a start where two theta_12 or theta_32 branches
    meet, from a root in a tight cluster) J is nearly singular and the full step would
    leave for another mode. A start whose step is not finite is dropped, as are those
    still open after max_evals evaluations. Only open starts are evaluated: the
    cost follows the starts still iterating (most take 2-4).
    """
    k = theta2.shape[0]
    out = numpy.array(theta2, dtype=float, copy=True)
    residual = numpy.full(k, numpy.inf)
    accuracy = numpy.full(k, numpy.inf)
    ok = numpy.zeros(k, dtype=bool)
    idx = numpy.arange(k)
    x, c1, s1 = out.copy(), cos1, sin1
    for _ in range(max_evals):
        if idx.size == 0:
            break
        D, J, det = constraints(c1, s1, numpy.cos(x), numpy.sin(x))
        step, acc, res = top_solve3(J, D, det[:, 0])
        with numpy.errstate(invalid="ignore", divide="ignore"):
            done = (res <= residual_tol) & (acc <= accuracy_tol)
            stay = ~done & (acc < numpy.inf)  # NaN and inf: dropped
            x = x - step * numpy.minimum(1.0, max_step / acc)[:, None]
        if done.any():
            hit = idx[done]
            out[hit], residual[hit], accuracy[hit], ok[hit] = x[done], res[done], acc[done], True
        if not stay.all():
            idx, x, c1, s1 = idx[stay], x[stay], c1[stay], s1[stay]
    return out, residual, accuracy, ok


def top_dedupe_rows(row, theta2, tol):
    """(K,) bool: the first of each set of repeats among candidates, per row.

    row (K,) the row of each candidate, theta2 (K, 3) wrapped to [-pi, pi). Sorted by
    (row, theta_12), the candidates whose theta_12 agree within tol with a given one
    are its neighbours, cyclically (theta_12 = +-pi): pairs are compared at distance
    w = 1, 2, ... until no pair at that distance agrees in theta_12, the later of two
    equal candidates (all three angles within tol, wrapped) being the repeat, so the
    first of a row is always kept. K log K for the sort; a mode's copies may be
    interleaved with another mode's of nearly equal theta_12.
    """
    # One key (rows apart by 8 > 2 pi): a tenth of lexsort's time. Rounding of the key
    # can swap candidates within ulp(8 row) (1e-11 for 1e5 rows) of each other, far
    # below tol, which the tests below do not need in order.
    order = numpy.argsort(row * 8.0 + (theta2[:, 0] + math.pi), kind="stable")
    r, th = row[order], theta2[order]
    k = r.size
    pos = numpy.arange(k)
    start = numpy.searchsorted(r, r, "left")
    count = numpy.searchsorted(r, r, "right") - start
    repeat = numpy.zeros(k, dtype=bool)

    def mark(a, b):  # of pairs (a, b) whose theta_12 agree, b repeats a if all agree
        d = numpy.abs(th[a] - th[b])
        same = ((d < tol) | (d > 2.0 * math.pi - tol)).all(-1)
        repeat[b[same]] = True

    for w in range(1, k):  # pairs at distance w agree in theta_12 only if at w - 1 some do
        later = pos[w:]
        near = (r[w:] == r[:-w]) & (th[w:, 0] - th[:-w, 0] < tol)  # sorted: >= 0
        mark(later[near] - w, later[near])
        first = pos[(pos - start < w) & (count > w)]
        partner = first - w + count[first]
        wrap = th[first, 0] - th[partner, 0] + 2.0 * math.pi < tol
        mark(first[wrap], partner[wrap])
        if not (near.any() or wrap.any()):
            break
    keep = numpy.ones(k, dtype=bool)
    keep[order[repeat]] = False
    return keep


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
