"""Bottom 3-PRR sliding-rail module: the paper's Section III-A (Eqs. 1-9).

Frames and signs follow docs/conventions.md: slider i sits at s_i = a_i + d_i u, the platform
joint at B_i = p + R(phi) b_i, and the rod c_i = B_i - s_i has fixed length rho_i.
Everything here is symbolic in the geometry except ``univariate_polynomial``, which
eliminates p_x, p_y on exact rationals for one geometry (fast on sparse rings, and
exact division is what removes the spurious factors).
"""

from dataclasses import dataclass

import sympy as sp
from sympy.polys.rings import ring

from .symbols import a, b, cross2, d, p_x, p_y, phi, rho, rot2, u_vec

POSE = (p_x, p_y, phi)


def platform_joint(i, pose=POSE):
    """B_i = p + R(phi) b_i in {s} (Eq. 2, right-hand side without c_i)."""
    px, py, ph = pose
    return sp.Matrix([px, py]) + rot2(ph) * b[i]


def slider_joint(i):
    """s_i = a_i + d_i u_i: the slider on its rail (Eq. 1 with d_ix = 0, docs/conventions.md)."""
    return a[i] + d[i] * u_vec(i)


def rod(i):
    """c_i = B_i - s_i, the loop closure of Eq. 1 solved for the rod."""
    return platform_joint(i) - slider_joint(i)


def loop_closure():
    """F_i = ||c_i||^2 - rho_i^2 = 0, i = 1..3: Eqs. 3-5 with c_ix, c_iy eliminated."""
    return [rod(i).dot(rod(i)) - rho[i] ** 2 for i in range(3)]


def inverse_kinematics_terms():
    """Closed-form IK of each slider: d_i = w_i.u - sigma_i sqrt(disc_i).

    With w_i = B_i - a_i, F_i = 0 is the quadratic d^2 - 2 d (w.u) + |w|^2 - rho^2 = 0,
    so d_i = w.u -/+ sqrt(rho_i^2 - (w x u)^2). The rod's side along the rail is
    (B_i - s_i).u = w.u - d_i = sigma_i sqrt(disc_i): choosing sigma_i = +1 or -1 is
    choosing docs/conventions.md's working-mode rule 1 for that leg. Returns (proj, disc).
    """
    proj, disc = [], []
    for i in range(3):
        w = platform_joint(i) - a[i]
        proj.append(w.dot(u_vec(i)))
        disc.append(rho[i] ** 2 - cross2(w, u_vec(i)) ** 2)
    return proj, disc


def rod_sides():
    """(B_i - s_i).u for each leg: the sign is docs/conventions.md's working-mode rule 1."""
    return [rod(i).dot(u_vec(i)) for i in range(3)]


def type2_matrix():
    """A with rows [c_i, (R b_i) x c_i]: docs/conventions.md's rule-2 matrix, dF/dpose = 2 A."""
    rows = []
    for i in range(3):
        c = rod(i)
        rb = rot2(phi) * b[i]
        rows.append([c[0], c[1], cross2(rb, c)])
    return sp.Matrix(rows)


def constraint_jacobians():
    """dF/dpose (3x3, type II) and dF/dd (3x3 diagonal, type I) of the loop closure.

    det(dF/dpose) = 0 is the direct-kinematics singularity, det(dF/dd) = 0 the inverse
    one (a rod normal to the rail).
    """
    F = sp.Matrix(loop_closure())
    return F.jacobian(sp.Matrix(POSE)), F.jacobian(sp.Matrix(d))


def rail_offsets():
    """Signed distances (B_i - a_k) x u_k of each platform joint from the line of slider
    k = 1, 2 (through a_k along u_k): three for line 1, then three for line 2.

    docs/conventions.md's rule 3 asks each platform joint to lie strictly between those
    two lines; which sign is inside is a geometry constant (kinegen.geometry.rail_sides).
    """
    return [cross2(platform_joint(i) - a[k], u_vec(k)) for k in (0, 1) for i in range(3)]


@dataclass
class Univariate:
    """The forward-kinematics polynomial of one geometry and its back-substitution.

    coeffs: sympy expressions in d_1..d_3, highest power of t first.
    degree: its true degree in t after the spurious factors are divided out.
    raw_degree: the degree before that (the paper's "8th-degree" count lives here).
    removed_isotropic: the power of (1 + t^2) divided out.
    removed_content: the factor free of t divided out (vanishes only where the
        elimination degenerates, e.g. two coincident rods).
    p_num: (N_x, N_y) and p_den Delta: p = N / Delta at a root t.
    """

    coeffs: list
    degree: int
    raw_degree: int
    removed_isotropic: int
    removed_content: sp.Expr
    p_num: tuple
    p_den: sp.Expr


def univariate_polynomial(values, t):
    """Eliminate p_x, p_y from Eqs. 6-9 for one geometry (numbers ``values``).

    Multiply each F_i by W = 1 + t^2 with cos = (1 - t^2)/W, sin = 2t/W (Eqs. 6-7).
    F_2 - F_1 and F_3 - F_1 are linear in p; Cramer gives p = N/Delta, and
    substituting into F_1 gives P(t) = W |N|^2 + (g_1.N) Delta + h_1 Delta^2 of degree
    10 in t. Exact division then removes (1 + t^2)^k (roots t = +-i, the isotropic
    spurious solutions) and the t-free content, leaving the true degree.
    """
    exact = {k: sp.Rational(repr(float(v))) for k, v in values.items()}
    R, d1, d2, d3, tt = ring("d_1 d_2 d_3 t", sp.QQ)
    dd = [d1, d2, d3]
    C, S, W = 1 - tt**2, 2 * tt, 1 + tt**2
    g, h = [], []
    for i in range(3):
        ax, ay = exact[f"a{i + 1}_x"], exact[f"a{i + 1}_y"]
        bx, by = exact[f"b{i + 1}_x"], exact[f"b{i + 1}_y"]
        ux, uy = exact[f"u{i + 1}_x"], exact[f"u{i + 1}_y"]
        ex, ey = ax + dd[i] * ux, ay + dd[i] * uy  # s_i
        rbx, rby = C * bx - S * by, S * bx + C * by  # W R(phi) b_i
        # W F_i = W |p|^2 + g_i . p + h_i
        g.append((2 * rbx - 2 * W * ex, 2 * rby - 2 * W * ey))
        bb, ee = bx**2 + by**2, ex**2 + ey**2
        h.append(W * (bb + ee - exact[f"rho_{i + 1}"] ** 2) - 2 * (ex * rbx + ey * rby))
    m = [[g[k][0] - g[0][0], g[k][1] - g[0][1]] for k in (1, 2)]
    k1, k2 = h[1] - h[0], h[2] - h[0]
    delta = m[0][0] * m[1][1] - m[0][1] * m[1][0]
    n_x = -(k1 * m[1][1] - m[0][1] * k2)
    n_y = -(m[0][0] * k2 - k1 * m[1][0])
    poly = W * (n_x**2 + n_y**2) + (g[0][0] * n_x + g[0][1] * n_y) * delta + h[0] * delta**2
    raw_degree = poly.degree(tt)
    k_iso = 0
    while True:
        (quot,), rem = poly.div([W])
        if rem != 0:
            break
        poly, k_iso = quot, k_iso + 1
    content = _content_in(poly, tt, R)
    poly = poly.quo(content) if content != 1 else poly
    degree = poly.degree(tt)
    coeffs = [_coeff_of(poly, tt, k, R) for k in range(degree, -1, -1)]
    return Univariate(
        coeffs=[sp.expand(c.as_expr()) for c in coeffs],
        degree=degree,
        raw_degree=raw_degree,
        removed_isotropic=k_iso,
        removed_content=sp.factor(content.as_expr()),
        p_num=(n_x.as_expr(), n_y.as_expr()),
        p_den=delta.as_expr(),
    )


def _coeff_of(poly, var, k, R):
    """The coefficient of var**k of a ring element, as a ring element free of var."""
    idx = R.gens.index(var)
    terms = {}
    for monom, coef in poly.terms():
        if monom[idx] == k:
            m = list(monom)
            m[idx] = 0
            terms[tuple(m)] = coef
    return R.from_dict(terms) if terms else R.zero


def _content_in(poly, var, R):
    """gcd of the t-coefficients: a factor free of t, made monic (positive leading)."""
    content = R.zero
    for k in range(poly.degree(var) + 1):
        content = content.gcd(_coeff_of(poly, var, k, R))
    if content.is_ground:
        return R.one
    return content.monic()
