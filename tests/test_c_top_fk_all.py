"""The generated C's global top FK (issue 8), each test naming its reference.

- C top_fk_all against NumPy's top_fk_modes as sets of passive angles, over the whole
  reachable workspace (uniform inside every limit, low q_z, tilt and cone edges, the
  type-II singularity: kinegen.reference.sample_top_workspace) plus random active
  angles, in double (the same algorithm: identical sets) and float (a theta_22 scan
  instead of the resultant's roots: every float mode is a NumPy mode; the few missed
  are counted against a bound).
- C top_fk_all against scipy.optimize.root from a grid of starts (kinegen.reference),
  on cases with 12-16 real modes.
- fk(ik(x)) == x in C over the same sample: 0 failures in double.
"""

import numpy as np
import pytest

from kinegen import cbuild, paths
from kinegen import reference as ref
from kinegen.robot import Robot

FOLDER = paths.GENERATED / "paper_table1" / "c"
REGIONS = {"uniform": 1500, "low": 400, "tilt": 300, "cone": 300, "singular": 150}
# theta_i1 with 16, 16, 14 and 12 real modes (tests/test_top_fk_global.py).
MANY_MODES = [
    [-1.64901393, -1.37915456, -1.34362696],
    [-1.60856795, -1.63605155, -1.30257738],
    [-1.69036328, -1.45188034, -1.12432253],
    [-1.51550151, -1.31966116, -1.15092633],
]
# theta_i1 (default geometry) with two of their 8 modes 3.2e-5 and 1.0e-5 rad apart in
# theta_22 (found among 25,000 whole-workspace rows): P's two near-double real roots
# there round to a complex pair, and the one start at its touch point found one twin.
TWINS = [
    [-0.23843257558474118, -0.23013686576750847, -0.3135543384464534],
    [-0.514390739793102, -0.4486516141677186, -0.5061822988563227],
]
# Float: a mode is the same as NumPy's within this (rad, wrapped max-norm), and the
# measured fraction of rows where float misses a mode (two modes within ~0.05 rad in
# theta_22 on one branch, closer than the scan resolves; 36 of 3650 rows measured) or
# merges two (within ~1e-3 rad: float's own accuracy there).
FLOAT_GAP = 2e-3
FLOAT_COUNT_LOSS = 0.02
FLOAT_POSE_TOL = 2e-3  # normwise, of matched modes (near-singular modes dominate)

pytestmark = pytest.mark.skipif(cbuild.find_compiler() is None, reason="no C compiler found")


@pytest.fixture(scope="module")
def sample():
    robot = Robot.default()
    rng = np.random.default_rng(8)
    pose = np.concatenate(
        [ref.sample_top_workspace(robot, n, rng, region) for region, n in REGIONS.items()]
    )
    theta1 = robot.kin.top_ik(pose).value
    rand = rng.uniform(robot.kin.THETA_MIN, robot.kin.THETA_MAX, (600, 3))
    return robot, pose, theta1, np.concatenate([theta1, np.array(MANY_MODES), rand])


@pytest.fixture(scope="module", params=["double", "float"])
def lib(request, tmp_path_factory):
    tmp = tmp_path_factory.mktemp(f"c_top_{request.param}")
    return cbuild.load(cbuild.compile_shared(FOLDER, tmp, real=request.param), "paper_table1")


def test_top_fk_all_equals_numpy_as_sets(lib, sample):
    robot, _, _, theta1 = sample
    tol = 1e-7 if lib.real == "double" else FLOAT_GAP
    r = cbuild.compare_top_modes(lib, robot.kin, theta1, tol=tol)
    n = theta1.shape[0]
    print(lib.real, r)
    assert r["status_mismatch"] == 0, r
    assert r["ok_rows"] >= 0.9 * n, r
    assert r["c_extra"] == 0, r  # every C mode is a true (NumPy) mode
    if lib.real == "double":
        assert r["count_mismatch"] == 0 and r["c_missing"] == 0, r
        assert r["max_normwise"] <= 1e-8, r  # each mode to TOP_ACCURACY_TOL (1e-9 rad)
    else:
        assert r["count_mismatch"] <= FLOAT_COUNT_LOSS * n, r
        assert r["max_normwise"] <= FLOAT_POSE_TOL, r


def test_top_fk_all_equals_scipy_from_many_starts(lib, sample):
    robot = sample[0]
    counts = []
    for th1 in MANY_MODES:
        poses, theta2, acc, count, status, _, _ = lib.call("top_fk_all", th1)
        assert status == 0
        n = int(count[0])
        mine = theta2.reshape(-1, 3)[:n]
        theirs = ref.scipy_top_modes(robot.geometry, np.array(th1), grid=5)
        tol = 1e-7 if lib.real == "double" else FLOAT_GAP
        assert cbuild._wrapped_gap(mine, theirs).max() < tol, "a mode scipy does not know"
        if lib.real == "double":
            assert cbuild._wrapped_gap(theirs, mine).max() < tol, "a scipy mode is missing"
            assert (acc[:n] < 1e-9).all()
        poses = poses.reshape(-1, 3)[:n]
        assert np.isfinite(poses).all() and np.isnan(poses.reshape(-1, 3)[n:]).all()
        counts.append(n)
    if lib.real == "double":
        assert counts == [16, 16, 14, 12]
    else:
        assert min(counts) >= 10, counts


def test_top_fk_all_finds_both_twins(lib, sample):
    """Both modes of a near-double root of P (3e-5 rad apart) in double, against NumPy's
    Bernstein roots and scipy from many starts; float merges modes within ~1e-3 rad (its
    resolution): there every C mode is a NumPy mode and at most the twin is lost."""
    robot = sample[0]
    for th1 in TWINS:
        _, theta2, _, count, status, _, _ = lib.call("top_fk_all", th1)
        assert status == 0
        mine = theta2.reshape(-1, 3)[: int(count[0])]
        m = robot.kin.top_fk_modes(np.array(th1))
        theirs = m.theta2[m.valid]
        if lib.real == "float":
            assert cbuild._wrapped_gap(mine, theirs).max() < FLOAT_GAP
            assert len(mine) >= len(theirs) - 1
            continue
        scipy = ref.scipy_top_modes(robot.geometry, np.array(th1), grid=5)
        assert len(mine) == len(theirs) == 8, (len(mine), len(theirs))
        assert cbuild._wrapped_gap(theirs, mine).max() < 1e-7, "a NumPy mode is missing"
        assert cbuild._wrapped_gap(scipy, mine).max() < 1e-7, "a scipy mode is missing"
        gaps = np.abs(np.diff(np.sort(mine[:, 1])))
        assert gaps.min() < 1e-4  # the twins are there, and apart


def test_fk_of_ik_over_the_whole_workspace(lib, sample):
    robot, pose, theta1, _ = sample
    back = lib.batch("top_fk", theta1)
    ok = back.status == 0
    err = np.abs(back.values[0][ok] - pose[ok]).max()
    print(lib.real, "fk(ik) failures", int((~ok).sum()), np.bincount(back.status), "max err", err)
    if lib.real == "double":
        assert ok.all(), np.bincount(back.status)
        assert err < 1e-7
    else:
        # Float refuses (WRONG_MODE / AMBIGUOUS) where it misses or merges the working
        # mode among modes closer than it resolves; never another answer.
        assert (~ok).sum() <= 0.005 * len(ok), np.bincount(back.status)
        assert set(np.unique(back.status[~ok])) <= {0, 3, 6, 7}
        assert err < 0.05
