"""The paper's printed equations, checked against our derivation: one verdict each.

Each test states the verdict in its name and docstring; it fails if the verdict is
wrong (e.g. if a printed formula that we record as wrong turned out to hold).
"""

import contextlib

import numpy as np
import pytest
import sympy as sp

from kinegen.derivation import bottom, description, top
from kinegen.derivation import symbols as sym
from kinegen.derivation.symbols import psi_x, psi_y, psi_z, q_x, q_y, q_z, t, theta1

# The paper's design: equal legs at 0, 120, 240 deg. The derivation is per leg; with
# the paper's angles and equal lengths it uses leg 1's symbols for every leg.
r_b, r_c, l_1, l_2 = sym.r_b[0], sym.r_c[0], sym.l_1[0], sym.l_2[0]
alpha = [sp.Integer(0), 2 * sp.pi / 3, 4 * sp.pi / 3]
PAPER = dict(description.PAPER_ANGLES) | {x.name: 1.0 for fam in top.LENGTHS for x in fam}


@pytest.fixture(autouse=True)
def paper_design():
    with top.fixed_angles(PAPER):
        yield


@contextlib.contextmanager
def general_lengths():
    """The paper's angles with every leg's lengths a symbol of its own (lengths left out
    of fixed_angles' values stay symbols; a geometry's differing lengths enter as numbers)."""
    values = {k: v for k, v in description.PAPER_ANGLES if k in description.ANGLE_NAMES}
    with top.fixed_angles(values):
        yield


sx, cx = sp.sin(psi_x), sp.cos(psi_x)
sy, cy = sp.sin(psi_y), sp.cos(psi_y)
sz, cz = sp.sin(psi_z), sp.cos(psi_z)

PRINTED_EQ13 = -r_c * (cz * sx * sy + cx * sz)  # O_c,y
PRINTED_EQ14 = -r_c / 2 * (cy * cz - cx * cz + sx * sy * sz)  # O_c,x
PRINTED_EQ15 = sp.atan(-sx * sy / (cx + cy))  # psi_z


def _random_angles(rng, n=20, scale=0.5):
    return [dict(zip((psi_x, psi_y), rng.uniform(-scale, scale, 2), strict=True)) for _ in range(n)]


def _leg_plane_residuals(qx, qy, pz, values):
    """The three leg-plane constraints at a numeric (psi_x, psi_y) (must vanish)."""
    subs = {**values, r_c: 60, q_z: 250} | {x: 60 for x in sym.r_c}
    pz_n = float(pz.subs(subs))
    subs[psi_z] = pz_n
    subs[q_x], subs[q_y] = float(qx.subs(subs)), float(qy.subs(subs))
    return [float(c.subs(subs)) for c in top.leg_plane_constraints()]


def _on_the_planes(rng, exprs, n=10):
    """exprs evaluated at random (psi_x, psi_y) with our psi_z (the leg-plane condition):
    our q_x, q_y solve all three planes in least squares, equal to a closed form that
    uses some of them only where psi_z satisfies the condition."""
    _, _, pz, _ = top.parasitic_motion()
    out = []
    for values in _random_angles(rng, n, scale=1.0):
        at = {**values, r_c: 60} | {x: 60 for x in sym.r_c}
        at[psi_z] = float(pz.subs(at))
        out.append([float(e.subs(at)) for e in exprs])
    return np.array(out)


def test_eq13_holds_as_printed(rng):
    """Eq. 13, O_c,y = -r_c (c psi_z s psi_x s psi_y + c psi_x s psi_z): holds."""
    qx, qy, _, _ = top.parasitic_motion()
    got = _on_the_planes(rng, [qy, PRINTED_EQ13])
    assert np.abs(got[:, 0] - got[:, 1]).max() < 1e-9


def test_eq14_has_a_sign_error(rng):
    """Eq. 14 as printed has the wrong overall sign: O_c,x = +r_c/2 (...), not -r_c/2."""
    qx, _, _, _ = top.parasitic_motion()
    got = _on_the_planes(rng, [qx, PRINTED_EQ14])
    assert np.abs(got[:, 0] - got[:, 1]).max() > 1e-3
    assert np.abs(got[:, 0] + got[:, 1]).max() < 1e-9  # the corrected form: -(printed)


def test_eq14_as_printed_violates_the_leg_planes(rng):
    """Numerically: with the printed q_x, legs 2 and 3 leave their planes when tilted."""
    qx, qy, pz, _ = top.parasitic_motion()
    for values in _random_angles(rng, 5):
        ours = _leg_plane_residuals(qx, qy, pz, values)
        printed = _leg_plane_residuals(PRINTED_EQ14, qy, pz, values)
        assert max(abs(r) for r in ours) < 1e-9
        assert max(abs(r) for r in printed[1:]) > 1e-3


def test_eq15_holds_as_printed_in_the_principal_branch(rng):
    """Eq. 15, psi_z = atan(-s_x s_y / (c_x + c_y)): holds (with c_x + c_y > 0)."""
    qx, qy, _, _ = top.parasitic_motion()
    for values in _random_angles(rng, 10, scale=1.2):
        res = _leg_plane_residuals(qx, qy, PRINTED_EQ15, values)
        assert max(abs(r) for r in res) < 1e-9


def test_the_per_leg_parasitic_motion_reduces_to_eqs_13_to_15(rng):
    """Derived for per-leg radii (each leg its own r_c,i symbol) and evaluated for equal
    ones, q_x, q_y, psi_z equal the paper's Eqs. 13 and 15 and our corrected Eq. 14:
    the symmetric design is the general derivation's special case."""
    with general_lengths():
        gx, gy, gz, _ = top.parasitic_motion()
    assert {sym.r_c[1], sym.r_c[2]} <= (gx + gy).free_symbols  # truly per leg
    for values in _random_angles(rng, 10, scale=1.0):
        pz = float(PRINTED_EQ15.subs(values))
        at = {**values, psi_z: pz, r_c: 60} | {x: 60 for x in sym.r_c}
        assert abs(float(gz.subs(at)) - pz) < 1e-12
        assert abs(float(gy.subs(at)) - float(PRINTED_EQ13.subs(at))) < 1e-9
        assert abs(float(gx.subs(at)) + float(PRINTED_EQ14.subs(at))) < 1e-9


def test_eq17_to_19_hold_with_eq24s_convention():
    """Eqs. 17-19, the x, y, z components of Eq. 16: hold with O_i3 = O_i1 + r_i1 + r_i2."""
    th2 = sp.symbols("theta_12 theta_22 theta_32", real=True)
    for i in range(3):
        o3 = top.leg_point(i)
        ca, sa = sp.cos(alpha[i]), sp.sin(alpha[i])
        eq17 = l_2 * sp.cos(th2[i]) * ca - (o3[0] - ca * (r_b + l_1 * sp.cos(theta1[i])))
        eq18 = l_2 * sp.cos(th2[i]) * sa - (o3[1] - sa * (r_b + l_1 * sp.cos(theta1[i])))
        eq19 = l_2 * sp.sin(th2[i]) - (-o3[2] - l_1 * sp.sin(theta1[i]))
        for e in (eq17, eq18, eq19):
            assert sp.simplify(e) == 0


def _eq20(o3x, o3z, a, rb, l1, l2, sign):
    """Eq. 20 as printed, with its A_i, B_i, C_i."""
    ca = np.cos(a)
    A = 2 * l1 * ca * (rb * ca - o3x)
    B = 2 * l1 * o3z * ca**2
    C = o3x**2 - 2 * rb * o3x * ca + ca**2 * (rb**2 + l1**2 - l2**2 + o3z**2)
    return 2 * np.arctan((-B + sign * np.sqrt(A**2 + B**2 - C**2)) / (C - A))


def test_eq20_holds_with_the_plus_root_for_the_working_mode(robot, rng):
    """Eq. 20 holds as printed; its '+' root is the knee-outward working mode, '-' the other."""
    from kinegen import reference as ref

    g = robot.geometry
    pose = ref.sample_poses(robot, 200, rng)
    q = robot.ik(pose)
    six = np.column_stack([robot.parasitic(pose)[:, :2], pose[:, 3:], robot.parasitic(pose)[:, 2]])
    t_ = g.top
    for qi, si in zip(q, six, strict=True):
        pts = ref.platform_points(g, si)
        for i in range(3):
            args = (pts[i][0], pts[i][2], ref.ALPHA[i], t_.base_radius[i], t_.lower_link[i])
            minus = _eq20(*args, t_.upper_link[i], -1)
            plus = _eq20(*args, t_.upper_link[i], +1)
            assert abs(plus - qi[3 + i]) < 1e-9
            assert abs(minus - qi[3 + i]) > 1e-3


def test_eq6_to_9_give_degree_six_not_eight_in_general():
    """'an 8th-degree polynomial': for a general 3-PRR the true degree is 6.

    Our elimination yields degree 10 before (1 + t^2)^2 (the isotropic roots t = +-i)
    and a t-free factor are divided out; a random rational geometry stands in for the
    general case. The paper's "at most eight solutions" is an overcount.
    """
    rng = np.random.default_rng(7)
    values = {}
    for i in (1, 2, 3):
        values[f"u{i}_x"], values[f"u{i}_y"] = 0.6, 0.8
        values[f"a{i}_x"], values[f"a{i}_y"] = rng.integers(-200, 200, 2)
        values[f"b{i}_x"], values[f"b{i}_y"] = rng.integers(-60, 60, 2)
        values[f"rho_{i}"] = float(rng.integers(150, 300))
    uni = bottom.univariate_polynomial(values, t)
    assert uni.raw_degree == 10
    assert uni.removed_isotropic == 2
    assert uni.degree == 6


def test_default_geometry_polynomial_is_quartic(robot):
    """The paper's design (shared joint, equal rods 2 and 3): degree 4, and the
    factor (d_2 - d_3)^2 drops out; rule 3 (joint between the rails) halves the four
    to the paper's 'two'."""
    assert robot.kin.POLY_DEGREE == 4
    uni = bottom.univariate_polynomial(robot.geometry.numeric_values(), t)
    d2, d3 = sp.symbols("d_2 d_3")
    content = uni.removed_content.subs(
        {s: sp.Symbol(s.name) for s in uni.removed_content.free_symbols}
    )
    assert sp.expand(content - (d2 - d3) ** 2) == 0
