"""The float C build (the Cortex-M4 build) never reports a non-solution as OK.

Rows are drawn near the bottom module's type-II singularity, where float cannot
resolve every assembly mode: bottom poses inside the workspace box, kept where the
loop-closure Jacobian's inverse norm (beta, computed in double by NumPy at the true
pose) is large. Compared against: double Newton on the loop closures started from
each float answer (the answer must lie within ERR_BOUND of the true solution it
converges to, and that solution must be in the working mode for fk, or be the true
pose for fk_nearest). Float may refuse such rows (SINGULAR), never guess.
"""

import numpy as np
import pytest

from kinegen import cbuild, paths
from kinegen.plain.linalg3 import inv_norm3, solve3
from kinegen.robot import Robot

pytestmark = pytest.mark.skipif(cbuild.find_compiler() is None, reason="no C compiler found")

ERR_BOUND = 0.02  # mm (and mm of |b| dphi): float's certified error near singularity
N_DRAW = 60_000
REPRODUCER = [-287.5646765265827, 120.36200259507882, -53.91382853799618] + [
    -0.6569699986588182
] * 3


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    kin = Robot.default().kin
    folder = paths.GENERATED / "paper_table1" / "c"
    c = cbuild.load(
        cbuild.compile_shared(folder, tmp_path_factory.mktemp("f"), real="float"), "paper_table1"
    )
    rng = np.random.default_rng(1201)
    pose = np.c_[
        rng.uniform(-110, 90, N_DRAW),
        rng.uniform(-180, 235, N_DRAW),
        np.radians(rng.uniform(-60, 145, N_DRAW)),
    ]
    r = kin.bottom_ik(pose)
    pose, d = pose[r.status == 0], r.value[r.status == 0]
    J = kin.bottom_residual(d, pose)[1] * np.array([1.0, 1.0, 1.0 / kin.METRIC_B])
    beta = inv_norm3(J)
    near = (beta > 0.05) & (beta < 50.0)  # near the singularity, not on it
    q = np.c_[d[near], np.tile(kin.HOME_ACTUATORS[3:], (near.sum(), 1))]
    return kin, c, q, pose[near]


def _true_solution(kin, d, pose):
    """Double Newton on the loop closures from each answer: the root it reaches."""
    x = pose.copy()
    for _ in range(30):
        F, J = kin.bottom_residual(d, x)
        x = x - np.where(np.isfinite(s := solve3(J, F)), s, 0.0)
    F, _ = kin.bottom_residual(d, x)
    dist = np.abs(x - pose) * np.array([1.0, 1.0, kin.METRIC_B])
    return x, dist.max(-1), np.abs(F).max(-1)


def _angle_free(a, b, kin):
    e = np.abs(a - b)
    e[:, 2] = np.abs(np.angle(np.exp(1j * (a[:, 2] - b[:, 2])))) * kin.METRIC_B
    return e.max(-1)


def test_sample_is_near_the_singularity(setup):
    _, _, q, _ = setup
    assert q.shape[0] >= 1000, q.shape  # the checks below are not vacuous


def test_fk_ok_answers_are_working_mode_solutions(setup):
    kin, c, q, _ = setup
    b = c.batch("fk", q)
    ok = b.status == 0
    assert ok.mean() > 0.5, ok.mean()  # float still answers most of these rows
    bottom = b.values[0][ok][:, :3]
    root, dist, res = _true_solution(kin, q[ok, :3], bottom)
    assert res.max() < 1e-6 and dist.max() <= ERR_BOUND, (res.max(), dist.max())
    assert kin.bottom_working_mode(q[ok, :3], root).all()
    refused = np.unique(b.status[~ok])
    assert set(refused.tolist()) <= {kin.SINGULAR, kin.WRONG_MODE, kin.UNREACHABLE}, refused
    print(f"\nfk float near singularity: {ok.sum()}/{ok.size} OK, worst {dist.max():.2e} mm")


def test_fk_nearest_from_the_true_pose_stays_on_it(setup):
    kin, c, q, pose = setup
    previous = np.c_[pose, np.tile(kin.HOME_POSE[3:], (pose.shape[0], 1))]
    b = c.batch("fk_nearest", q, previous)
    ok = b.status == 0
    assert ok.mean() > 0.5, ok.mean()
    err = _angle_free(b.values[0][ok][:, :3], pose[ok], kin)
    assert err.max() <= ERR_BOUND, np.sort(err)[-5:]
    print(f"\nfk_nearest float near singularity: {ok.sum()}/{ok.size} OK, worst {err.max():.2e} mm")


def test_bottom_fk_all_lists_only_solutions(setup):
    kin, c, q, _ = setup
    b = c.batch("bottom_fk_all", q[:, :3])
    poses, counts = b.values[0].reshape(-1, kin.POLY_DEGREE + 1, 3), b.values[1].ravel()
    rows = np.flatnonzero(b.status == 0)
    assert rows.size > 0.5 * q.shape[0]
    for k in range(kin.POLY_DEGREE + 1):
        has = rows[counts[rows] > k]
        _, dist, res = _true_solution(kin, q[has, :3], poses[has, k])
        assert res.max(initial=0) < 1e-6 and dist.max(initial=0) <= ERR_BOUND, (k, dist.max())


def test_the_reported_row_is_answered_right_or_refused(setup):
    kin, c, _, _ = setup
    q = np.array(REPRODUCER)
    value, status = c.fk(q)
    truth = kin.fk(q[None]).value[0]
    assert status == kin.SINGULAR or np.abs(value - truth).max() <= ERR_BOUND, (status, value)
