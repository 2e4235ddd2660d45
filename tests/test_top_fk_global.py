"""The top module's global forward kinematics (issue 8), each test naming its reference.

- The elimination's pieces against the independent model (kinegen.reference, written
  from docs/conventions.md) and against exact resultants on sparse rings (SymPy).
- The derived degrees and factors (default and a general per-leg geometry).
- top_fk_all as a set against scipy.optimize.root from a grid of starts, with cases of
  12-16 real modes.
- fk(ik(x)) == x over the whole reachable workspace inside every limit (uniform with
  rejection, dense near the lower q_z edge, the tilt and cone edges and the type-II
  singularity), with the independent model's closure as the judge of each answer.
- fk(q, previous) near each non-working mode returns that mode (docs/conventions.md's metric).
- The closed-form top IK against an independent two-circle construction, folded knees
  included.
"""

import numpy as np
import pytest
import sympy as sp

from kinegen import reference as ref
from kinegen.derivation import description, top
from kinegen.plain import top_global

# theta_i1 with 16, 14 and 12 real modes on the default geometry (found by a search
# over the active-angle box; the modes themselves are checked against scipy below).
MANY_MODES = [
    [-1.64901393, -1.37915456, -1.34362696],
    [-1.60856795, -1.63605155, -1.30257738],
    [-1.69036328, -1.45188034, -1.12432253],
    [-1.51550151, -1.31966116, -1.15092633],
]


def _theta1(kin, rng, n):
    return rng.uniform(kin.THETA_MIN, kin.THETA_MAX, (n, 3))


def _ref_d(g, theta1, theta2):
    """D_ij = |O_i3 - O_j3|^2 - |c_i - c_j|^2 from the independent model (mm^2)."""
    pts = ref.leg_points(g, theta1, theta2)
    c = ref.platform_joints(g)
    pairs = ((0, 1), (0, 2), (1, 2))
    return np.array([((pts[i] - pts[j]) ** 2).sum() - ((c[i] - c[j]) ** 2).sum() for i, j in pairs])


def test_pair_and_biquadratic_forms_match_the_independent_model(any_robot, rng):
    kin, g = any_robot.kin, any_robot.geometry
    th1 = _theta1(kin, rng, 40)
    th2 = rng.uniform(-np.pi, np.pi, (40, 3))
    forms = kin.top_pair_forms(np.cos(th1), np.sin(th1))
    biq = kin.top_biquadratic(np.cos(th1), np.sin(th1))
    x = np.tan((th2 - kin.TOP_OFFSET) / 2)
    pairs = ((0, 1), (0, 2), (1, 2))
    for n in range(40):
        want = _ref_d(g, th1[n], th2[n])
        v = np.stack([np.ones(3), np.cos(th2[n]), np.sin(th2[n])], -1)
        for k, (i, j) in enumerate(pairs):
            got = v[i] @ forms[k][n] @ v[j]
            xi, xj = x[n, i] ** np.arange(3), x[n, j] ** np.arange(3)
            got_biq = xi @ biq[k][n] @ xj / ((1 + x[n, i] ** 2) * (1 + x[n, j] ** 2))
            assert abs(got - want[k]) < 1e-8 * kin.TOP_RESIDUAL_SCALE
            assert abs(got_biq - want[k]) < 1e-8 * kin.TOP_RESIDUAL_SCALE


def test_resultant_x1_is_the_sylvester_determinant(robot, rng):
    """R(x2, x3) against numpy.linalg.det of the 4x4 Sylvester matrix of the quadratics."""
    kin = robot.kin
    th1 = _theta1(kin, rng, 20)
    e12, e13, _ = kin.top_biquadratic(np.cos(th1), np.sin(th1))
    R = kin.top_resultant_x1(e12.reshape(-1, 9), e13.reshape(-1, 9))[0]
    for n in range(20):
        x2, x3 = rng.uniform(-2, 2, 2)
        f = e12[n] @ x2 ** np.arange(3)  # coefficients of x1^0..2
        h = e13[n] @ x3 ** np.arange(3)
        syl = np.array(
            [
                [f[2], f[1], f[0], 0],
                [0, f[2], f[1], f[0]],
                [h[2], h[1], h[0], 0],
                [0, h[2], h[1], h[0]],
            ]
        )
        want = np.linalg.det(syl)
        got = x2 ** np.arange(5) @ R[n] @ x3 ** np.arange(5)
        assert abs(got - want) <= 1e-10 * np.abs(syl).max() ** 4


def _per_leg_values(geometry_values):
    return description.elimination_values(geometry_values)


def test_second_resultant_matches_the_exact_elimination(robot):
    """P from 17 Sylvester determinants and a DFT == the exact ring resultant, normalized."""
    kin = robot.kin
    ts = [sp.Rational(1, 3), sp.Rational(-4, 5), sp.Rational(-2, 3)]
    cs = [((1 - t**2) / (1 + t**2), 2 * t / (1 + t**2)) for t in ts]
    exact = description.top_elimination_facts(robot.geometry.numeric_values(), cs)
    want = np.array([float(c) for c in exact["poly"].to_dense()], dtype=float)
    th1 = np.array([np.arctan2(float(s), float(c)) for c, s in cs])
    e12, e13, e23 = kin.top_biquadratic(np.cos(th1), np.sin(th1))
    R = kin.top_resultant_x1(e12.ravel(), e13.ravel())[0]
    got = top_global.top_resultant_coefficients(R, e23)
    assert exact["degree"] == 16 and got.shape == (17,)
    got, want = got / got[0], want / want[0]
    assert np.abs(got - want).max() <= 1e-8 * np.abs(want).max()


def test_derived_degrees_and_factors():
    """Raw degree 16, no (1 + x^2)^k and no x2-free factor, true degree 16, for the
    default geometry (where P splits into two octics) and a general per-leg one
    (irreducible); sympy.factor_list is the judge of the factors."""
    from kinegen.geometry import default_geometry

    ts = [sp.Rational(2, 7), sp.Rational(-3, 4), sp.Rational(-1, 6)]
    cs = [((1 - t**2) / (1 + t**2), 2 * t / (1 + t**2)) for t in ts]
    default = top.elimination(_per_leg_values(default_geometry().numeric_values()), cs)
    general = {
        "r_b1": 70, "r_b2": 66, "r_b3": 73, "l_11": 180, "l_12": 185, "l_13": 178,
        "l_21": 220, "l_22": 215, "l_23": 224, "k_12": sp.Rational(-49, 100),
        "k_13": sp.Rational(-51, 100), "k_23": sp.Rational(-47, 100),
        "s_12": 6000, "s_13": 6300, "s_23": 5800,
    }  # fmt: skip
    general = top.elimination({k: sp.Rational(v) for k, v in general.items()}, cs)
    for out, factors in ((default, [8, 8]), (general, [16])):
        assert out["raw_degree"] == 16 and out["isotropic"] == 0 and out["degree"] == 16
        _, parts = sp.factor_list(out["poly"].as_expr())
        assert sorted(sp.degree(f) for f, m in parts for _ in range(m)) == factors


def _cases(robot, rng):
    kin = robot.kin
    th = _theta1(kin, rng, 600)
    count = kin.top_fk_all(th)[1].sum(-1)
    picks = list(th[np.argsort(-count)[:3]]) + list(th[:3])
    if robot.geometry.name == "paper_table1":
        picks = [np.array(t) for t in MANY_MODES] + picks[3:]
    return picks


def test_fk_all_equals_scipy_from_many_starts(any_robot, rng):
    kin, g = any_robot.kin, any_robot.geometry
    counts = []
    for th1 in _cases(any_robot, rng):
        modes = kin.top_fk_modes(th1)
        ours = modes.theta2[modes.valid]
        theirs = ref.scipy_top_modes(g, th1, grid=5)
        assert modes.status == 0 and len(theirs) > 0

        def gap(a, b):
            return np.abs((a[:, None] - b[None] + np.pi) % (2 * np.pi) - np.pi).max(-1).min(-1)

        assert gap(theirs, ours).max() < 1e-7, "a scipy mode is missing"
        assert gap(ours, theirs).max() < 1e-7, "a mode scipy does not know"
        for p6, t2 in zip(modes.pose6[modes.valid], ours, strict=True):
            closure = ref.leg_points(g, th1, t2) - ref.platform_points(g, p6)
            assert np.abs(closure).max() < 1e-8
            assert abs(p6[5]) <= np.pi / 2 + 1e-12  # psi_z on its principal branch
        assert (modes.accuracy[modes.valid] < 1e-9).all()
        counts.append(len(ours))
    if g.name == "paper_table1":
        assert counts[:4] == [16, 16, 14, 12]
    assert max(counts) >= 12


REGIONS = {"uniform": 1500, "low": 400, "tilt": 300, "cone": 300, "singular": 150}


@pytest.mark.parametrize("region", list(REGIONS))
def test_fk_of_ik_is_the_pose_over_the_whole_workspace(any_robot, rng, region):
    kin = any_robot.kin
    pose = ref.sample_top_workspace(any_robot, REGIONS[region], rng, region)
    assert len(pose) == REGIONS[region]
    th1 = kin.top_ik(pose).value
    back = kin.top_fk(th1)
    assert (back.status == 0).all(), np.bincount(back.status)
    # The answer's accuracy follows the pose's conditioning (type-II edge included).
    assert np.abs(back.value - pose).max() < 1e-7


def test_nearest_previous_returns_each_non_working_mode(any_robot, rng):
    """A previous state 0.3 mm / 0.1 deg from any mode (working or not) returns it."""
    kin = any_robot.kin
    hits = 0
    for th1 in _cases(any_robot, rng):
        modes = kin.top_fk_modes(th1)
        p6 = modes.pose6[modes.valid]
        poses = modes.poses[modes.valid]
        for k in range(len(p6)):
            others = np.delete(p6, k, 0)
            if len(others) and kin.top_distance(others, p6[k]).min() < 4.0:
                continue  # another mode within 2 mm: "nearest" is not this test's question
            prev = poses[k] + np.array([0.3, np.radians(0.1), -np.radians(0.1)])
            free = kin.top_fk6(th1, prev, limits=False)
            assert free.status == 0 and np.abs(free.value - p6[k]).max() < 1e-9
            r = kin.top_fk6(th1, prev)  # with limits: that mode, or its limit
            assert r.status in (0, kin.JOINT_LIMIT)
            if r.status == 0:
                assert np.abs(r.value - p6[k]).max() < 1e-9
            hits += 1
    assert hits >= 10


@pytest.mark.parametrize("region", ["uniform", "low", "tilt", "cone"])
def test_top_ik_accuracy_over_the_whole_workspace(any_robot, rng, region):
    """Closed-form top IK (issue 8 item 3) against an independent two-circle construction
    in each leg plane, folded knees (the low region) included, and its loop closure in
    the independent model."""
    kin, g = any_robot.kin, any_robot.geometry
    pose = ref.sample_top_workspace(any_robot, 300, rng, region)
    ik = kin.top_ik_full(pose).value
    six = np.column_stack([kin.parasitic(pose)[:, :2], pose, kin.parasitic(pose)[:, 2]])
    alpha, _, zero = ref.leg_angles(g)
    worst = 0.0
    for th, p6 in zip(ik, six, strict=True):
        plat = ref.platform_points(g, p6)
        assert np.abs(ref.leg_points(g, th[:3], th[3:]) - plat).max() < 1e-9
        for i, a in enumerate(alpha):
            l1, l2, rb = g.top.lower_link[i], g.top.upper_link[i], g.top.base_radius[i]
            # Leg plane: u along e_i from O_i1, w up. Knees: the circles (0, l1), (P, l2).
            P = np.array([plat[i] @ [np.cos(a), np.sin(a), 0.0] - rb, plat[i][2]])
            d = np.hypot(*P)
            along = (l1**2 - l2**2 + d**2) / (2 * d)
            across = np.sqrt(l1**2 - along**2)
            perp = np.array([-P[1], P[0]]) / d
            best = None
            for knee in (along * P / d + across * perp, along * P / d - across * perp):
                t1 = np.arctan2(-knee[1], knee[0])
                upper = (P - knee) / l2
                t2 = np.arctan2(-upper[1], upper[0])
                if np.sin(t1 - t2) > 0:  # docs/conventions.md rule 1: the knee points outward
                    best = (t1 - zero[i], t2)  # the reading: physical angle - zero
            wrap = (np.array(best) - th[[i, i + 3]] + np.pi) % (2 * np.pi) - np.pi
            if across > 1.0:  # away from a stretched or fully folded leg (ill-posed there)
                worst = max(worst, np.abs(wrap).max())
    assert worst < 1e-10
