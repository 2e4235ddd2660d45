"""Every status code of the generated C, triggered on purpose, with the leg and limit it
names; each case is also run through the NumPy backend, which must say the same, and
the outputs of a failed call must be left untouched (NaN in the batch shim)."""

import ctypes
import math

import numpy as np
import pytest

from kinegen import cbuild, paths
from kinegen.arrays import ArrayInputError
from kinegen.robot import Robot
from kinegen.status import CODE, LIMIT

pytestmark = pytest.mark.skipif(cbuild.find_compiler() is None, reason="no C compiler found")

FOLDER = paths.GENERATED / "paper_table1" / "c"


@pytest.fixture(scope="module")
def c(tmp_path_factory):
    return cbuild.load(
        cbuild.compile_shared(FOLDER, tmp_path_factory.mktemp("c_st")), "paper_table1"
    )


@pytest.fixture(scope="module")
def kin():
    return Robot.default().kin


def _home(kin):
    return np.asarray(kin.HOME_POSE, float), np.asarray(kin.HOME_ACTUATORS, float)


def _expect(c, name, inputs, status, leg=0, limit="NONE"):
    *values, s, got_leg, got_limit = c.call(name, *inputs)
    assert (s, got_leg, got_limit) == (CODE[status], leg, LIMIT[limit]), (name, inputs)
    real = [v for v in values if v.dtype != np.intc]
    if status == "OK":
        assert all(np.isfinite(v).all() for v in real)
    else:
        assert all(np.isnan(v).all() for v in real), "outputs written on failure"


def _numpy_says(result, status, leg=0, limit="NONE"):
    got = (int(np.ravel(result.status)[0]), int(np.ravel(result.leg)[0]))
    assert got + (int(np.ravel(result.limit)[0]),) == (CODE[status], leg, LIMIT[limit])


def test_ok_at_home(c, kin):
    pose, q = _home(kin)
    _expect(c, "ik", [pose], "OK")
    _expect(c, "fk", [q], "OK")
    _expect(c, "jacobian", [q, pose], "OK")
    back, status = c.fk(c.ik(pose)[0])
    assert status == 0 and np.max(np.abs(back - pose)) < 1e-9


def test_bad_input(c, kin):
    pose, q = _home(kin)
    for bad in (math.nan, math.inf, -math.inf):
        p = pose.copy()
        p[4] = bad
        _expect(c, "ik", [p], "BAD_INPUT")
        _numpy_says(kin.ik(p), "BAD_INPUT")
        qq = q.copy()
        qq[1] = bad
        _expect(c, "fk", [qq], "BAD_INPUT")
        _expect(c, "bottom_fk_nearest", [q[:3], np.array([0.0, bad, 0.0])], "BAD_INPUT")
        _numpy_says(kin.bottom_fk(q[:3], np.array([0.0, bad, 0.0])), "BAD_INPUT")
        _expect(c, "top_fk_joints", [q[3:], np.array([bad, 0.0, 0.0])], "BAD_INPUT")
        _expect(c, "transform", [p], "BAD_INPUT")
        _expect(c, "needle_tip", [p], "BAD_INPUT")
        _expect(c, "jacobian", [q, p], "BAD_INPUT")


def test_unreachable(c, kin):
    pose, q = _home(kin)
    # Rod 1 (250 mm) cannot reach its rail 160 mm + 50 mm away when p_x = -400 mm.
    p = pose.copy()
    p[0] = -400.0
    _expect(c, "ik", [p], "UNREACHABLE", 1, "RAIL_REACH")
    _numpy_says(kin.ik(p), "UNREACHABLE", 1, "RAIL_REACH")
    # The platform 1000 mm above the base: top leg 1 (whole-robot leg 4) cannot reach.
    p = pose.copy()
    p[3] = 1000.0
    _expect(c, "ik", [p], "UNREACHABLE", 4, "LEG_REACH")
    _expect(c, "top_ik", [p[3:]], "UNREACHABLE", 1, "LEG_REACH")
    _numpy_says(kin.ik(p), "UNREACHABLE", 4, "LEG_REACH")
    # Sliders far apart along the rails: no real assembly mode.
    d = np.array([-380.0, 380.0, -380.0])
    _expect(c, "bottom_fk", [d], "UNREACHABLE")
    _expect(c, "bottom_fk_all", [d], "UNREACHABLE")
    _numpy_says(kin.bottom_fk(d), "UNREACHABLE")


def test_joint_limits(c, kin):
    pose, q = _home(kin)
    qq = q.copy()
    qq[2] = 450.0  # stroke [-400, 400]
    _expect(c, "fk", [qq], "JOINT_LIMIT", 3, "STROKE")
    _numpy_says(kin.fk(qq), "JOINT_LIMIT", 3, "STROKE")
    qq = q.copy()
    qq[4] = math.radians(25.0)  # active angle [-100, 20] deg: top leg 2 = robot leg 5
    _expect(c, "fk", [qq], "JOINT_LIMIT", 5, "ACTIVE_ANGLE")
    _numpy_says(kin.fk(qq), "JOINT_LIMIT", 5, "ACTIVE_ANGLE")
    p = pose.copy()
    p[4] = math.radians(33.0)  # tilt limit 30 deg
    _expect(c, "top_ik", [p[3:]], "JOINT_LIMIT", 0, "TILT")
    _numpy_says(kin.top_ik(p[3:]), "JOINT_LIMIT", 0, "TILT")
    p = pose.copy()
    p[1] = 300.0  # slider 2 beyond its stroke
    r = kin.ik(p)
    _expect(c, "ik", [p], "JOINT_LIMIT", int(r.leg), "STROKE")


def test_cone_limit(c, kin):
    """S-joint cones: a tall tilted pose and a low strongly tilted one (found by a scan)."""
    poses = [
        [11.54, -11.63, 0.298, 345.2, 0.2227, 0.1806],
        [35.74, -46.64, 0.138, 143.9, 0.4358, 0.0498],
        [30.19, 42.35, -0.140, 234.7, -0.0687, 0.5172],
    ]
    for p in np.array(poses):
        r = kin.ik(p)
        assert r.status == CODE["JOINT_LIMIT"] and r.limit == LIMIT["CONE"] and r.leg >= 4
        _expect(c, "ik", [p], "JOINT_LIMIT", int(r.leg), "CONE")


def test_singular(c, kin):
    # Sliders 2 and 3 level: the elimination divides by (d_2 - d_3)^2 (default geometry).
    d = np.array([-200.0, 100.0, 100.0])
    _expect(c, "bottom_fk", [d], "SINGULAR")
    _numpy_says(kin.bottom_fk(d), "SINGULAR")
    # Upper links horizontal in a symmetric pose: dD/dtheta_2 is exactly singular.
    theta1 = np.asarray(kin.HOME_ACTUATORS[3:], float)
    _expect(c, "top_fk_joints", [theta1, np.zeros(3)], "SINGULAR")
    assert kin.top_fk_joints(theta1[None], np.zeros((1, 3)))[2][0] == CODE["SINGULAR"]


def test_no_convergence(c, kin):
    """Newton from the home seed on active angles no platform can follow: the seeded
    cap (NEWTON_SEEDED_MAX_ITER, 10) of iterations, in C and NumPy.

    (Newton there keeps |D| near 1e4 mm^2 after 60 plain iterations. The angles used
    before, (-0.41, -1.18, -1.66), reach a root of D at wild passive angles after 48
    iterations once the stopping rule stopped spending two on the rounding floor.)
    """
    theta1 = np.array([0.307763712361494, -0.8185022905861755, -0.9618648600552286])
    *_, iters, status, _, _ = c.call("top_fk_joints", theta1, kin.HOME_THETA2)
    assert status == CODE["NO_CONVERGENCE"] and iters[0] == kin.NEWTON_SEEDED_MAX_ITER == 10
    assert kin.top_fk_joints(theta1[None], kin.HOME_THETA2[None])[2][0] == CODE["NO_CONVERGENCE"]


def test_wrong_mode(c, kin):
    """Bottom poses beyond det A = 0 (ROBOT.md rule 2): reachable, but another mode."""
    rng = np.random.default_rng(3)
    pose = np.zeros((4000, 3))
    pose[:, :2] = rng.uniform(-150.0, 150.0, (4000, 2))
    pose[:, 2] = rng.uniform(-1.2, 1.2, 4000)
    r = kin.bottom_ik(pose)
    rows = np.flatnonzero(r.status == CODE["WRONG_MODE"])[:20]
    assert rows.size >= 5
    for i in rows:
        _expect(c, "bottom_ik", [pose[i]], "WRONG_MODE")
    # The FK counterpart: sliders whose real modes all lie outside the working mode.
    q = rng.uniform(-400.0, 400.0, (4000, 3))
    r = kin.bottom_fk(q)
    rows = np.flatnonzero(r.status == CODE["WRONG_MODE"])[:20]
    assert rows.size >= 5
    for i in rows:
        _expect(c, "bottom_fk", [q[i]], "WRONG_MODE")


def test_names(c):
    lib = c.lib
    lib.paper_table1_status_name.restype = ctypes.c_char_p
    lib.paper_table1_limit_name.restype = ctypes.c_char_p
    assert lib.paper_table1_status_name(CODE["WRONG_MODE"]) == b"WRONG_MODE"
    assert lib.paper_table1_status_name(99) == b"?"
    assert lib.paper_table1_limit_name(LIMIT["CONE"]) == b"S-joint cone"


def _hostile_rows(rng, n, base, specials):
    """n rows of base with random entries replaced by specials (NaN, Inf, huge, ...)."""
    rows = np.tile(base, (n, 1))
    hit = rng.random(rows.shape) < 0.25
    rows[hit] = rng.choice(specials, hit.sum())
    return rows


@pytest.mark.filterwarnings("error::RuntimeWarning")  # a diverging start warns nowhere
def test_fk_nearest_hostile_previous_c_equals_numpy(c, kin):
    """C and NumPy give the same (status, leg, limit) on the same hostile rows: a
    previous state that is non-finite (top part too) or beyond PREVIOUS_*_MAX is
    BAD_INPUT; one far but within the bounds still picks the nearest mode."""
    pose, q = _home(kin)
    rng = np.random.default_rng(99)
    specials = [np.nan, np.inf, -np.inf, 1e308, -1e308, 1e300, 2e4, 9e3, -9e3, 0.0, 1e-300]
    prev = _hostile_rows(rng, 3000, pose, specials)
    qs = _hostile_rows(rng, 3000, q, [np.nan, np.inf, 1e308, 0.0, -0.5, q[0]])
    qs[::2] = q  # half with good actuators: the previous state decides
    got = c.batch("fk_nearest", qs, prev)
    ref = kin.fk(qs, prev)
    np.testing.assert_array_equal(got.status, ref.status)
    np.testing.assert_array_equal(got.leg, ref.leg)
    np.testing.assert_array_equal(got.limit, ref.limit)
    ok = got.status == CODE["OK"]
    assert 100 < ok.sum() < 2900
    np.testing.assert_allclose(got.values[0][ok], ref.value[ok], atol=1e-9)
    # The reproducer: before, both returned OK with the other assembly mode.
    for previous in [(0, 1e308, 0, 250, 0, 0), (0, 0, 0, np.nan, 0, 0), (0, 0, 0, 250, np.inf, 0)]:
        _expect(c, "fk_nearest", [q, np.array(previous)], "BAD_INPUT")
        _numpy_says(kin.fk(q, np.array(previous)), "BAD_INPUT")
    # Far but within the bound (1e4 mm): still the mode nearest to it, the working one.
    far, status, _, _ = c.call("fk_nearest", q, np.array([0.0, 9e3, 0.0, 250.0, 0.0, 0.0]))
    assert status == CODE["OK"] and np.max(np.abs(far - pose)) < 1e-9


# Finite but extreme values (and denormals, exact zeros, angles either side of the
# 64 rad rule): no row may raise a NumPy floating-point warning (an overflow inside a
# kernel is the solver's business: it must end as a status), and C says the same.
EXTREME = [1e308, -1e308, 1e200, -1e30, 1e15, 63.9, -64.1, 1e-310, -1e-310, 0.0, 3.2]


def test_extreme_finite_rows_warn_nowhere_and_c_equals_numpy(c, kin):
    pose, q = _home(kin)
    rng = np.random.default_rng(7)
    poses = _hostile_rows(rng, 600, pose, EXTREME)
    qs = _hostile_rows(rng, 600, q, EXTREME)
    cases = [
        ("ik", (poses,), lambda: kin.ik(poses)),
        ("fk", (qs,), lambda: kin.fk(qs)),
        ("fk_nearest", (qs, np.tile(pose, (600, 1))), lambda: kin.fk(qs, np.tile(pose, (600, 1)))),
        ("fk_nearest", (np.tile(q, (600, 1)), poses), lambda: kin.fk(np.tile(q, (600, 1)), poses)),
    ]
    for name, inputs, numpy_call in cases:
        with np.errstate(over="raise", divide="raise", invalid="raise"):  # warnings raise
            ref = numpy_call()
        got = c.batch(name, *inputs)
        np.testing.assert_array_equal(got.status, ref.status, err_msg=name)
        np.testing.assert_array_equal(got.leg, ref.leg, err_msg=name)
        ok = got.status == CODE["OK"]
        assert 0 < ok.sum() < len(ok), name  # the sample mixes answers and refusals
        np.testing.assert_allclose(got.values[0][ok], ref.value[ok], atol=1e-9, err_msg=name)
    # The pose maps have no status: an overflow is their ArithmeticError, an angle beyond
    # POSE_ANGLE_MAX their ArrayInputError (tests/test_c_pose_angles.py), never a warning.
    with np.errstate(over="raise", divide="raise", invalid="raise"):
        for row_q, row_x in zip(qs[:200], poses[:200], strict=True):
            try:
                kin.jacobian(row_q, row_x)
                kin.needle_tip(row_x)
            except (ArithmeticError, ArrayInputError) as e:
                assert not isinstance(e, FloatingPointError), e
