"""Top 3-RRS module: the paper's Section III-B (Eqs. 10-25), per leg.

Leg i lies in the vertical plane through z_b and e_i = (cos alpha_i, sin alpha_i, 0).
A link of length l at angle theta is l (cos(theta) e_i - sin(theta) z_b) (Eq. 24,
docs/conventions.md), so the spherical joint is O_i3 = (r_b,i + l_1,i c1 + l_2,i c2) e_i
- (l_1,i s1 + l_2,i s2) z_b, with theta_i1 the encoder reading plus its zero o_i. The
platform carries c_i = R_bc r_c,i (cos beta_i, sin beta_i, 0). The paper's design has
equal legs at alpha_i = beta_i = 0, 120, 240 deg and o_i = 0; nothing here assumes it
(tests/test_paper_equations.py checks the special case against the paper).
"""

from contextlib import contextmanager

import sympy as sp

from . import symbols as sym
from .symbols import (
    psi_x,
    psi_y,
    psi_z,
    q_x,
    q_y,
    q_z,
    theta1,
    theta2,
)

Z = sp.Matrix([0, 0, 1])

# The legs' angles (alpha_i, beta_i, o_i in degrees) and the plane sign enter the
# derivation as exact numbers of one geometry (fixed_angles): with symbolic angles the
# closed forms swell beyond use (the fused IK kernel alone ran for minutes). A length
# family whose legs are alike stays one symbol, substituted after the derivation
# (derivation/description.py); a family whose legs differ (a measured robot) enters as
# its numbers too: twelve independent length symbols swell the parasitic motion and the
# twist map past ten minutes, while the numbers give the same kernels in seconds.
_ANGLES: dict = {}


LENGTHS = (sym.r_b, sym.r_c, sym.l_1, sym.l_2)  # per-leg length symbols, by family


@contextmanager
def fixed_angles(values):
    """Derive with ``values`` (symbol name -> number) for the angle symbols of symbols.py;
    a length family whose three legs are equal in ``values`` is derived with leg 1's
    symbol for all (the symmetric design's closed forms then come out exact), one whose
    legs differ with its numbers."""
    names = [*sym.alpha_deg, *sym.beta_deg, *sym.o_deg, sym.plane_sign]
    old = dict(_ANGLES)
    _ANGLES.clear()
    _ANGLES.update({x: _angle_number(values[x.name]) for x in names})
    for fam in LENGTHS:
        if values.get(fam[0].name) is None:
            continue
        if len({values[x.name] for x in fam}) == 1:
            _ANGLES.update({fam[1]: fam[0], fam[2]: fam[0]})
        else:
            _ANGLES.update({x: sp.Float(float(values[x.name]), 17) for x in fam})
    try:
        yield
    finally:
        _ANGLES.clear()
        _ANGLES.update(old)


def _angle_number(value):
    """Degrees (or the sign) as SymPy takes them: exact for multiples of 15 deg, where
    cos and sin have closed forms that cancel exactly (the paper's 0, 120, 240); a
    17-digit float otherwise (exact cos(pi/600) would stay symbolic and swell)."""
    v = float(value)
    if v % 15.0 == 0.0:
        return sp.Integer(int(v))
    return sp.Float(v, 17)


def _per_angles(f):
    """Cache f's result per fixed_angles state (parasitic_motion is used by many kernels)."""
    cache: dict = {}

    def wrapped():
        key = tuple(sorted((str(k), v) for k, v in _ANGLES.items()))
        if key not in cache:
            cache[key] = f()
        return cache[key]

    wrapped.__doc__, wrapped.__name__ = f.__doc__, f.__name__
    return wrapped


def _fixed(expr):
    e = sp.sympify(expr).xreplace(_ANGLES)
    if e.is_number and e.has(sp.Float):
        # pi x 0.3 / 180 as one float: cos() of it then evaluates at once, where cos of
        # the product would stay a symbol through the derivation.
        return sp.Float(e.evalf(20), 17)
    return e


def rb_(i):
    return _fixed(sym.r_b[i])


def rc_(i):
    return _fixed(sym.r_c[i])


def l1_(i):
    return _fixed(sym.l_1[i])


def l2_(i):
    return _fixed(sym.l_2[i])


def alpha_(i):
    """alpha_i [rad], leg i's base angle."""
    return _fixed(sym.alpha[i])


def beta_(i):
    """beta_i [rad], leg i's platform joint angle in {c}."""
    return _fixed(sym.beta[i])


def zero_(i):
    """o_i [rad], leg i's active encoder zero."""
    return _fixed(sym.theta_zero[i])


def rot_x(x):
    return sp.Matrix([[1, 0, 0], [0, sp.cos(x), -sp.sin(x)], [0, sp.sin(x), sp.cos(x)]])


def rot_y(x):
    return sp.Matrix([[sp.cos(x), 0, sp.sin(x)], [0, 1, 0], [-sp.sin(x), 0, sp.cos(x)]])


def rot_z(x):
    return sp.Matrix([[sp.cos(x), -sp.sin(x), 0], [sp.sin(x), sp.cos(x), 0], [0, 0, 1]])


def rotation(px=psi_x, py=psi_y, pz=psi_z):
    """R_bc = R_x(psi_x) R_y(psi_y) R_z(psi_z) (paper, after T_bc)."""
    return rot_x(px) * rot_y(py) * rot_z(pz)


def radial(i):
    """e_i, the radial direction of leg i's plane."""
    return sp.Matrix([sp.cos(alpha_(i)), sp.sin(alpha_(i)), 0])


def tangent(i):
    """The joint axis of leg i's revolute joints: normal to its leg plane."""
    return sp.Matrix([-sp.sin(alpha_(i)), sp.cos(alpha_(i)), 0])


def platform_joint(i):
    """c_i in {c}: r_c,i (cos beta_i, sin beta_i, 0)."""
    return rc_(i) * sp.Matrix([sp.cos(beta_(i)), sp.sin(beta_(i)), 0])


def platform_point(i, rot=None, q=None):
    """O_i3 = q + R_bc c_i: the platform side of Eqs. 10-12."""
    rot = rotation() if rot is None else rot
    q = sp.Matrix([q_x, q_y, q_z]) if q is None else q
    return q + rot * platform_joint(i)


def link(length, angle, i):
    """A link vector of Eq. 24: length (cos(angle) e_i - sin(angle) z_b)."""
    return length * (sp.cos(angle) * radial(i) - sp.sin(angle) * Z)


def active_trig(i, angle=None):
    """cos, sin of the physical active angle theta_i1 + o_i, expanded by angle addition
    so that only cos/sin of the reading theta_i1 appear (the kernels' inputs)."""
    angle = theta1[i] if angle is None else angle
    co, so = sp.cos(zero_(i)), sp.sin(zero_(i))
    c, s = sp.cos(angle), sp.sin(angle)
    return c * co - s * so, s * co + c * so


def lower_link(i):
    """r_i1 = l_1,i (cos e_i - sin z_b) of the physical active angle."""
    c, s = active_trig(i)
    return l1_(i) * (c * radial(i) - s * Z)


def base_joint(i):
    """O_i1 = r_b,i e_i (bb_i in the paper)."""
    return rb_(i) * radial(i)


def knee(i):
    """O_i2 = O_i1 + r_i1."""
    return base_joint(i) + lower_link(i)


def leg_point(i):
    """O_i3 = O_i1 + r_i1 + r_i2: the leg side of Eq. 16."""
    return knee(i) + link(l2_(i), theta2[i], i)


def leg_plane_constraints():
    """O_i3 . tangent_i = 0: each spherical joint stays in its leg plane (3 equations)."""
    return [sp.expand(platform_point(i).dot(tangent(i))) for i in range(3)]


def plane_weights():
    """w with sum_i w_i t_i = 0 over the joint axes t_i (w_i: the 2x2 determinant of
    the other two axes), times plane_sign (the geometry's orientation, symbols.py)."""
    t = [tangent(i) for i in range(3)]
    return [_fixed(sym.plane_sign) * (t[(i + 1) % 3][0] * t[(i + 2) % 3][1]
                          - t[(i + 1) % 3][1] * t[(i + 2) % 3][0])
            for i in range(3)]  # fmt: skip


@_per_angles
def parasitic_motion():
    """q_x, q_y, psi_z from the leg-plane constraints (our Eqs. 13-15, any legs).

    Each constraint t_i . (q + R c_i) = 0 is linear in q_x, q_y and, at fixed psi_x,
    psi_y, in (cos psi_z, sin psi_z): -sin(alpha_i) q_x + cos(alpha_i) q_y + P_i cos psi_z
    + Q_i sin psi_z = 0. The weights w of plane_weights eliminate q: A cos psi_z + B sin
    psi_z = 0 with A = sum w_i P_i, B = sum w_i Q_i, so psi_z = atan2(-A, B) on the
    principal branch (docs/conventions.md rule 3: B > 0 near home, where
    kinegen.geometry's sign of w holds). q_x, q_y then solve the three planes in least
    squares (consistent: the residual is zero). The symmetric design reduces this to
    tan(psi_z) = -s_x s_y / (c_x + c_y) and the paper's Eqs. 13-14.
    Returns (q_x, q_y, psi_z, the eliminated condition A cos psi_z + B sin psi_z), with
    q_x, q_y as functions of psi_x, psi_y, psi_z.
    """
    eqs = leg_plane_constraints()
    cz, sz = sp.symbols("_cz _sz")
    lin = [sp.expand(sp.expand_trig(e).subs({sp.cos(psi_z): cz, sp.sin(psi_z): sz})) for e in eqs]
    w = plane_weights()
    a_coef = sp.expand(sum(w[i] * lin[i].coeff(cz) for i in range(3)))
    b_coef = sp.expand(sum(w[i] * lin[i].coeff(sz) for i in range(3)))
    pz = sp.atan2(*_without_common_factor(-a_coef, b_coef))
    rows = sp.Matrix([[lin[i].coeff(q_x), lin[i].coeff(q_y)] for i in range(3)])
    rest = sp.Matrix([lin[i] - rows[i, 0] * q_x - rows[i, 1] * q_y for i in range(3)])
    rest = rest.subs({cz: sp.cos(psi_z), sz: sp.sin(psi_z)})
    qxy = -(rows.T * rows).inv() * (rows.T * rest)
    cond = a_coef * sp.cos(psi_z) + b_coef * sp.sin(psi_z)
    return sp.expand(qxy[0]), sp.expand(qxy[1]), pz, cond


def _without_common_factor(y, x):
    """(y, x) / g for the common positive factor g of their terms (atan2 keeps its value):
    the symmetric design's 3 sqrt(3) r_c / 2 drops out, leaving the paper's Eq. 15."""
    for _ in range(2):  # the symbolic factor first, then the rational content
        cy = sp.factor_terms(y).as_independent(psi_x, psi_y, as_Add=False)[0]
        cx = sp.factor_terms(x).as_independent(psi_x, psi_y, as_Add=False)[0]
        g = sp.gcd(cy, cx)
        if not g.is_positive:
            g = sp.gcd(*(sp.Abs(c.as_coeff_Mul()[0]) for c in (cy, cx)))
        if g.is_positive and g != 1:
            y, x = sp.expand(y / g), sp.expand(x / g)
    return y, x


def full_pose(qz=q_z, px=psi_x, py=psi_y):
    """(q, R_bc) with the parasitic terms substituted: a function of (q_z, psi_x, psi_y)."""
    qx, qy, pz, _ = parasitic_motion()
    sub = {psi_x: px, psi_y: py}
    pz = pz.subs(sub)
    q = sp.Matrix([qx.subs(sub).subs(psi_z, pz), qy.subs(sub).subs(psi_z, pz), qz])
    return q, rotation(px, py, pz), pz


def ik_leg_terms():
    """Closed-form IK of each leg (our form of Eq. 20).

    In leg i's plane the spherical joint sits at radial offset rho_i = O_i3.e_i - r_b
    and height h_i = O_i3.z. Eliminating theta_i2 from Eqs. 17-19 leaves
    2 l_1 rho cos(theta) - 2 l_1 h sin(theta) = rho^2 + h^2 + l_1^2 - l_2^2, whose
    knee-outward root (docs/conventions.md rule 1) is theta_i1 = acos(k_1) - atan2(h, rho), and then
    theta_i2 = -acos(k_2) - atan2(h, rho), with the law-of-cosines arguments k_1, k_2.
    Returns per leg (rho, h, k_1, k_2), in terms of (q_z, psi_x, psi_y).
    """
    q, rot, _ = full_pose()
    out = []
    for i in range(3):
        o3 = platform_point(i, rot, q)
        rho = o3.dot(radial(i)) - rb_(i)
        h = o3[2]
        n2 = rho**2 + h**2
        k1 = (l1_(i) ** 2 + n2 - l2_(i) ** 2) / (2 * l1_(i) * sp.sqrt(n2))
        k2 = (l2_(i) ** 2 + n2 - l1_(i) ** 2) / (2 * l2_(i) * sp.sqrt(n2))
        out.append((rho, h, k1, k2))
    return out


def distance_constraints():
    """F = (D_1, D_2, D_3) of Eqs. 21-23 in theta_i2, and J = dF/dtheta_i2 (Eq. 25)."""
    pts = [leg_point(i) for i in range(3)]
    F = sp.Matrix(
        [(pts[i] - pts[j]).dot(pts[i] - pts[j]) - joint_distance2(i, j) for i, j in PAIRS]
    )
    return F, F.jacobian(sp.Matrix(theta2))


def joint_distance2(i, j):
    """|c_i - c_j|^2 on the platform (3 r_c^2 for the symmetric design)."""
    v = platform_joint(i) - platform_joint(j)
    return sp.simplify(v.dot(v))


def _frame(points):
    """[x y z] of three points: x toward the first from their centroid, z normal."""
    mid = (points[0] + points[1] + points[2]) / 3
    x = points[0] - mid
    x = x / sp.sqrt(x.dot(x))
    z = (points[1] - points[0]).cross(points[2] - points[0])
    z = z / sp.sqrt(z.dot(z))
    return sp.Matrix.hstack(x, z.cross(x), z), mid


def pose_from_joints():
    """(q, R_bc, psi) recovered from the three spherical joints O_i3.

    The joint triangle's frame in {b} (x toward O_13 from the centroid, z its normal)
    times the same frame of the c_i in {c}, transposed, is R_bc; q = centroid(O) - R_bc
    centroid(c). (The symmetric design's c_i frame is the identity and its centroid 0.)
    psi inverts R_x R_y R_z: psi_y = atan2(R_02, hypot(R_12, R_22)), psi_x = atan2(-R_12,
    R_22), psi_z = atan2(-R_01, R_00).
    """
    world, mid = _frame([leg_point(i) for i in range(3)])
    body, mid_c = _frame([platform_joint(i) for i in range(3)])
    rot = world * body.T
    q = mid - rot * mid_c
    py = sp.atan2(rot[0, 2], sp.sqrt(rot[1, 2] ** 2 + rot[2, 2] ** 2))
    px = sp.atan2(-rot[1, 2], rot[2, 2])
    pz = sp.atan2(-rot[0, 1], rot[0, 0])
    return q, rot, (px, py, pz)


def knee_signs():
    """sin(theta_i1 + o_i - theta_i2): knee outward when positive (top rule 1)."""
    return [sp.sin(theta1[i] + zero_(i) - theta2[i]) for i in range(3)]


def s_joint_heights():
    """Height of O_i3 above the knee O_i2, -l_2,i sin(theta_i2) (docs/conventions.md rule 2)."""
    return [-l2_(i) * sp.sin(theta2[i]) for i in range(3)]


def upper_links_in_platform():
    """Rows r_i2 / l_2 seen in {c}: R_bc^T times the upper link's unit vector.

    The S-joint cone limit is the angle between this and its value at home (docs/conventions.md).
    """
    rot = rotation()
    rows = [(rot.T * link(1, theta2[i], i)).T for i in range(3)]
    return sp.Matrix.vstack(*rows)


def level_seed_cos():
    """cos(theta_i2) of the level platform (q = (0, 0, q_z), no tilt): the S joint's
    radial offset r_c,i cos(beta_i - alpha_i) reached by r_b,i + l_1,i cos(theta_i1 + o_i)
    + l_2,i cos(theta_i2): the FK's fallback seed where the second-order one is out of
    reach."""
    out = []
    for i in range(3):
        radial_c = rc_(i) * sp.cos(beta_(i) - alpha_(i))
        out.append((radial_c - rb_(i) - l1_(i) * active_trig(i)[0]) / l2_(i))
    return out


def leg_length_constraints(qz=q_z, px=psi_x, py=psi_y):
    """G_i = ||O_i3(pose) - O_i2(theta_i1)||^2 - l_2^2: the top's loop closure in pose."""
    q, rot, _ = full_pose(qz, px, py)
    out = []
    for i in range(3):
        v = platform_point(i, rot, q) - knee(i)
        out.append(v.dot(v) - l2_(i) ** 2)
    return sp.Matrix(out)


def constraint_jacobians():
    """dG/d(q_z, psi_x, psi_y) (type II) and dG/dtheta_i1 (type I, diagonal)."""
    G = leg_length_constraints()
    return G.jacobian(sp.Matrix([q_z, psi_x, psi_y])), G.jacobian(sp.Matrix(theta1))


def ik_solution_terms():
    """The closed-form IK with every limit and mode quantity of its solution, fused.

    theta_i1, theta_i2 of ik_leg_terms substituted into the knee signs, S-joint
    heights, tilt, upper links and det dD/dtheta_i2, so one kernel shares their trig.
    Returns (k1, k2, theta (theta_11..theta_31, theta_12..theta_32), knee, s_above,
    cos_tilt, link_c, det_d) in terms of (q_z, psi_x, psi_y).
    """
    from .velocity import determinant

    legs = ik_leg_terms()
    _, _, pz, _ = parasitic_motion()
    # the reading: the physical angle less the encoder zero o_i
    th1 = [sp.acos(leg[2]) - sp.atan2(leg[1], leg[0]) - zero_(i) for i, leg in enumerate(legs)]
    th2 = [-sp.acos(leg[3]) - sp.atan2(leg[1], leg[0]) for leg in legs]
    _, jac = distance_constraints()
    # cos/sin of the solved angles by angle addition, once: acos(k) -/+ atan2(h, rho)
    # has cos = k rho/n -/+ sqrt(1 - k^2) h/n (n = |(rho, h)|), so no trig of the solved
    # angles is left, only that of psi_x, psi_y; expand_trig then runs on the small
    # expressions in the angle symbols, not on the substituted ones (which swell).
    trig = {}
    for i, (rho, h, k1, k2) in enumerate(legs):
        n = sp.sqrt(rho**2 + h**2)
        ce, se = rho / n, h / n
        r1, r2 = sp.sqrt(1 - k1**2), sp.sqrt(1 - k2**2)
        c_phys, s_phys = k1 * ce + r1 * se, r1 * ce - k1 * se  # acos(k1) - elev
        co, so = sp.cos(zero_(i)), sp.sin(zero_(i))
        trig[sp.cos(theta1[i])] = c_phys * co + s_phys * so  # reading = phys - o_i
        trig[sp.sin(theta1[i])] = s_phys * co - c_phys * so
        trig[sp.cos(theta2[i])] = k2 * ce - r2 * se  # -(acos(k2) + elev)
        trig[sp.sin(theta2[i])] = -(r2 * ce + k2 * se)
    trig[sp.cos(psi_z)], trig[sp.sin(psi_z)] = sp.cos(pz), sp.sin(pz)

    def fused(e):
        return sp.expand_trig(e).xreplace(trig)

    return (
        [leg[2] for leg in legs],
        [leg[3] for leg in legs],
        th1 + th2,
        [fused(e) for e in knee_signs()],
        [fused(e) for e in s_joint_heights()],
        fused(rotation()[2, 2]),
        upper_links_in_platform().applyfunc(fused),
        fused(determinant(jac, "d")),
    )


def fk_check_terms():
    """Pose and mode/limit quantities of solved joints, from R_bc of the joint triangle.

    Returns (pose6, knee, s_above, cos_tilt, link_c, cos_sum) with cos_sum =
    cos(psi_x) + cos(psi_y) (docs/conventions.md top rule); the rotation comes straight from the
    spherical joints, so no sin/cos of the recovered angles is needed.
    """
    q, rot, psi = pose_from_joints()
    links = sp.Matrix.vstack(*[link(1, theta2[i], i).T for i in range(3)])
    # sin(theta_i1 - theta_i2) expanded shares the sin/cos the joint points need;
    # cos(atan2(y, x)) is x / |(x, y)| (SymPy evaluates it so).
    return (
        list(q) + list(psi),
        [sp.expand_trig(e) for e in knee_signs()],
        s_joint_heights(),
        rot[2, 2],
        (rot.T * links.T).T,
        sp.cos(psi[0]) + sp.cos(psi[1]),
    )


# ---------------------------------------------------------------- global FK (elimination)
# x_i = tan((theta_i2 - OFFSET) / 2). With OFFSET = -pi/2, x = 0 is the upper link
# pointing straight up, |x| < 1 exactly when the S joint is above its knee (docs/conventions.md
# rule 2, every working-mode root in (-1, 1)), and x = inf is the link pointing straight
# down (theta_i2 = pi/2): that angle is real, so the solvers keep a slot for it.
OFFSET = -sp.pi / 2


def leg_symbols():
    """Per-leg symbols of the elimination (docs/conventions.md "per-leg geometry").

    Per leg i: base radius r_b,i, links l_1,i and l_2,i; per pair (i, j):
    k_ij = cos(alpha_i - alpha_j) (e_i . e_j, the leg planes' angle) and the squared
    S-joint distance s_ij = |c_i - c_j|^2 on the platform. Nothing assumes equal legs.
    """
    rb = list(sp.symbols("r_b1 r_b2 r_b3", positive=True))
    l1 = list(sp.symbols("l_11 l_12 l_13", positive=True))
    l2 = list(sp.symbols("l_21 l_22 l_23", positive=True))
    k = {p: sp.Symbol(f"k_{p[0] + 1}{p[1] + 1}", real=True) for p in PAIRS}
    s = {p: sp.Symbol(f"s_{p[0] + 1}{p[1] + 1}", positive=True) for p in PAIRS}
    return rb, l1, l2, k, s


PAIRS = ((0, 1), (0, 2), (1, 2))


def design_legs():
    """leg_symbols()' pair symbols -> the geometry file's: k_ij = cos(alpha_i - alpha_j)
    and s_ij = |c_i - c_j|^2 (the radii and links are the same symbols)."""
    _, _, _, k, s = leg_symbols()
    sub = {}
    for i, j in PAIRS:
        sub[k[i, j]] = sp.cos(alpha_(i) - alpha_(j))
        sub[s[i, j]] = joint_distance2(i, j)
    return sub


def pair_forms(cos1, sin1):
    """D_ij = v_i^T M_ij v_j with v = (1, cos(theta_2), sin(theta_2)) (Eqs. 21-23).

    O_i3 = (r_b,i + l_1,i cos(theta_i1) + l_2,i cos(theta_i2)) e_i
    - (l_1,i sin(theta_i1) + l_2,i sin(theta_i2)) z_b, so |O_i3 - O_j3|^2 - s_ij is,
    after cos^2 + sin^2 = 1, bilinear in (1, cos, sin) of theta_i2 and theta_j2: each
    D_ij is one linear equation in cos/sin(theta_j2) once theta_i2 is known (the
    back-substitution). cos1, sin1: cos/sin(theta_i1) (symbols or numbers).
    Returns {(i, j): 3x3 Matrix M_ij} over leg_symbols().
    """
    rb, l1, l2, k, s = leg_symbols()
    c2 = sp.symbols("_c1:4")
    s2 = sp.symbols("_s1:4")
    out = {}
    for i, j in PAIRS:
        # In the plane spanned by e_i, e_j (angle with cos k_ij) and z_b.
        ri = rb[i] + l1[i] * cos1[i] + l2[i] * c2[i]
        rj = rb[j] + l1[j] * cos1[j] + l2[j] * c2[j]
        hi = l1[i] * sin1[i] + l2[i] * s2[i]
        hj = l1[j] * sin1[j] + l2[j] * s2[j]
        dist2 = ri**2 + rj**2 - 2 * k[i, j] * ri * rj + (hi - hj) ** 2 - s[i, j]
        unit = {s2[i] ** 2: 1 - c2[i] ** 2, s2[j] ** 2: 1 - c2[j] ** 2}
        poly = sp.Poly(sp.expand(sp.expand(dist2).subs(unit)), c2[i], s2[i], c2[j], s2[j])
        basis = [(0, 0), (1, 0), (0, 1)]  # 1, cos, sin
        M = sp.zeros(3, 3)
        for (ci, si, cj, sj), coeff in zip(poly.monoms(), poly.coeffs(), strict=True):
            assert ci + si <= 1 and cj + sj <= 1, "D_ij is not bilinear"
            M[basis.index((ci, si)), basis.index((cj, sj))] += coeff
        out[i, j] = M
    return out


def half_angle_map():
    """T with v W = T (1, x, x^2): v = (1, cos, sin) of theta = OFFSET + 2 atan(x), W = 1 + x^2."""
    x = sp.Symbol("x")
    w = 1 + x**2
    c, s = (1 - x**2), 2 * x  # cos, sin of 2 atan(x), times W
    co, so = sp.cos(OFFSET), sp.sin(OFFSET)
    v = [w, co * c - so * s, so * c + co * s]
    return sp.Matrix([[sp.Poly(e, x).coeff_monomial(x**n) for n in range(3)] for e in v])


def biquadratic_forms(forms):
    """E_ij = T^T M_ij T: W_i W_j D_ij = sum E_ij[a, b] x_i^a x_j^b, biquadratic."""
    T = half_angle_map()
    return {p: sp.expand(T.T * M * T) for p, M in forms.items()}


def resultant_x1():
    """R(x2, x3) = Res_x1(W_1 W_2 D_12, W_1 W_3 D_13) over generic coefficients.

    Two quadratics in x1 (a x1^2 + b x1 + c, d x1^2 + e x1 + f): the Sylvester
    determinant, (a f - c d)^2 - (a e - b d)(b f - c e), degree <= 4 in x2 and in x3.
    Returns (e12, e13, R): the 3x3 coefficient symbols and the 5x5 Matrix R[m, n] of
    x2^m x3^n. The second elimination (x3) is left to the solvers: the 6x6 Sylvester
    matrix of R and W_2 W_3 D_23 in x3 has degree 16 in x2 (2 rows of degree 4, 4 of
    degree 2), the published bound for 3-RS mechanisms; its closed-form coefficients
    would be thousands of terms, its values at 17 points are cheap.
    """
    x1, x2, x3 = sp.symbols("x1 x2 x3")
    e12 = sp.Matrix(3, 3, lambda a, b: sp.Symbol(f"e12_{a}{b}"))
    e13 = sp.Matrix(3, 3, lambda a, b: sp.Symbol(f"e13_{a}{b}"))
    f = [sum(e12[a, b] * x2**b for b in range(3)) for a in range(3)]  # coeff of x1^a
    g = [sum(e13[a, c] * x3**c for c in range(3)) for a in range(3)]
    a, b, c = f[2], f[1], f[0]
    d, e, ff = g[2], g[1], g[0]
    res = sp.Poly((a * ff - c * d) ** 2 - (a * e - b * d) * (b * ff - c * e), x2, x3)
    R = sp.zeros(5, 5)
    for (m, n), coeff in zip(res.monoms(), res.coeffs(), strict=True):
        R[m, n] = coeff
    return e12, e13, R


def elimination(values, cos_sin1):
    """The univariate polynomial of one geometry at one theta_i1, on exact rationals.

    values: leg_symbols() name -> number; cos_sin1: three (cos, sin) of theta_i1 as
    Rationals. Eliminates x1 then x3 by resultants on sparse rings (STYLE.md), then
    divides out (1 + x2^2)^k (isotropic roots) and the x2-free content.
    With theta_i1 as numbers, the x2-free content is one number: a zero one would mean
    a degenerate elimination (P identically 0), so it is reported as "content".
    Returns dict(raw_degree, isotropic, content, degree, poly (monic ring element in
    x2), r12 (R(x2, x3))).
    """
    from sympy.polys.rings import ring

    rb, l1, l2, k, s = leg_symbols()
    syms = rb + l1 + l2 + [k[p] for p in PAIRS] + [s[p] for p in PAIRS]
    exact = {x: sp.Rational(values[x.name]) for x in syms}
    forms = pair_forms([c for c, _ in cos_sin1], [s_ for _, s_ in cos_sin1])
    E = {p: M.xreplace(exact) for p, M in biquadratic_forms(forms).items()}
    Rg, y1, y2, y3 = ring("x1 x2 x3", sp.QQ)
    X = (y1, y2, y3)

    def biq(p):
        i, j = p
        return sum(
            (
                sp.QQ.from_sympy(sp.expand(E[p][a, b])) * X[i] ** a * X[j] ** b
                for a in range(3)
                for b in range(3)
            ),
            Rg.zero,
        )

    r12 = biq((0, 1)).resultant(biq((0, 2)))  # in x1 (first generator): ring (x2, x3)
    Rs, z3, z2 = ring("x3 x2", sp.QQ)
    P = r12.set_ring(Rs).resultant(biq((1, 2)).drop(0).set_ring(Rs))  # in x3: ring (x2,)
    raw = P.degree()
    Px, x = ring("x2", sp.QQ)
    P = P.set_ring(Px) if P.ring != Px else P
    w = 1 + x**2
    iso = 0
    while P != 0:
        q, r = P.div([w])
        if r != 0:
            break
        P, iso = q[0], iso + 1
    content = P.LC
    P = P.monic()
    return {
        "raw_degree": raw,
        "isotropic": iso,
        "content": content,
        "degree": P.degree(),
        "poly": P,
        "r12": r12,
    }
