"""The top FK's tracking fast path (issue 8): Newton from the previous state, answering
only where its certificate proves the global answer. Compared against the global solve
(_top_fk6_global: every real mode from the resultant, then the nearest), in NumPy and
in the generated C (double and float).

- Tracking sequences through the whole workspace (previous = the last answer, steps of
  a 1 kHz loop): wherever the fast path answers, it is the global answer.
- Previous states near every mode, working or not: the same.
- Midway between two close modes the certificate must decline (by its own argument:
  the other mode is at least L_2 sin(R / 2) away, so a previous state at half
  that distance from both can never pass), and the global solve decides.
"""

import numpy as np
import pytest

from kinegen import cbuild, paths
from kinegen import reference as ref
from kinegen.plain.top_fk import top_fk6_global
from kinegen.plain.top_terms import top_pose6_principal
from kinegen.plain.top_tracking import top_tracked
from kinegen.robot import Robot

FOLDER = paths.GENERATED / "paper_table1" / "c"


@pytest.fixture(scope="module")
def setup():
    robot = Robot.default()
    kin = robot.kin
    rng = np.random.default_rng(21)
    pose = np.concatenate(
        [ref.sample_top_workspace(robot, n, rng, r) for r, n in (("uniform", 300), ("low", 60))]
    )
    # Tracking sequences: 30 steps from each start along a random direction, a 1 kHz
    # tick of 50 mm/s and 0.5 rad/s.
    steps = rng.normal(0.0, [0.05, 0.0005, 0.0005], (len(pose), 3))
    path = pose[:, None, :] + np.arange(30)[None, :, None] * steps[:, None, :]
    path = path.reshape(-1, 3)
    th1 = kin.top_ik(path)
    keep = th1.status == 0
    return robot, path[keep], th1.value[keep]


def _modes_near(kin, theta1, rng, per=2):
    """(theta1, previous) with previous 0.3 mm / 0.002 rad from every mode of a few rows."""
    m = kin.top_fk_modes(theta1)
    rows, prevs = [], []
    for i in range(theta1.shape[0]):
        for p in m.poses[i][m.valid[i]]:
            for _ in range(per):
                rows.append(theta1[i])
                prevs.append(p + rng.normal(0.0, [0.3, 0.002, 0.002]))
    return np.array(rows), np.array(prevs)


def test_numpy_fast_path_is_the_global_answer(setup):
    robot, path, th1 = setup
    kin = robot.kin
    # previous = the pose one tick before (the sequence's own previous point)
    prev = np.roll(path, 1, axis=0)
    prev[::30] = path[::30]
    _, fast, _, _ = top_tracked(kin, th1, prev)
    got = kin.top_fk6(th1, prev)
    want = top_fk6_global(kin, th1, prev, True)
    assert fast.mean() > 0.8, fast.mean()  # the fast path does answer while tracking
    np.testing.assert_array_equal(got.status, want.status)
    ok = got.status == 0
    assert np.abs(got.value[ok] - want.value[ok]).max() < 1e-7  # the global mode: to 1e-9 rad
    rng = np.random.default_rng(5)
    rows, prevs = _modes_near(kin, th1[::97], rng)
    _, fast, _, _ = top_tracked(kin, rows, prevs)
    got, want = kin.top_fk6(rows, prevs), top_fk6_global(kin, rows, prevs, True)
    np.testing.assert_array_equal(got.status, want.status)
    ok = got.status == 0
    assert np.abs(got.value[ok] - want.value[ok]).max() < 1e-7  # the global mode: to 1e-9 rad
    assert fast.any() and not fast.all()


def test_numpy_fast_path_declines_between_close_modes(setup):
    robot, _, th1 = setup
    kin = robot.kin
    m = kin.top_fk_modes(th1[::7])
    rows, prevs = [], []
    for i in range(m.valid.shape[0]):
        p6, poses = m.pose6[i][m.valid[i]], m.poses[i][m.valid[i]]
        for a in range(len(p6)):
            d = kin.top_distance(p6, p6[a])
            d[a] = np.inf
            b = int(np.argmin(d))
            if d[b] < 100.0:  # two modes within 10 mm: previous at their midpoint
                rows.append(th1[::7][i])
                prevs.append(0.5 * (poses[a] + poses[b]))
    assert len(rows) >= 10
    _, fast, _, _ = top_tracked(kin, np.array(rows), np.array(prevs))
    assert not fast.any()


@pytest.mark.skipif(cbuild.find_compiler() is None, reason="no C compiler found")
@pytest.mark.parametrize("real", ["double", "float"])
def test_c_fast_path_is_the_global_answer(setup, real, tmp_path):
    robot, path, th1 = setup
    kin = robot.kin
    c = cbuild.load(cbuild.compile_shared(FOLDER, tmp_path, real=real), "paper_table1")
    prev = np.roll(path, 1, axis=0)
    prev[::30] = path[::30]
    rng = np.random.default_rng(6)
    rows, prevs = _modes_near(kin, th1[::97], rng)
    tol = 1e-7 if real == "double" else 2e-3
    for a, b in ((th1, prev), (rows, prevs)):
        got = c.batch("top_fk6", a, b)
        want = top_fk6_global(kin, a, b, True)
        same = got.status == want.status
        if real == "float":
            # float refuses where the nearest mode may have a twin it does not resolve
            # (plain/top_fk.c: 78 of the 10,422 tracking rows, on a few sequences that
            # pass near a type-II singularity; 0 near the modes); elsewhere equal but
            # where float misses a mode (test_c_backend's bound)
            refused = ~same & np.isin(got.status, [kin.SINGULAR, kin.AMBIGUOUS])
            refused &= want.status == 0
            print(real, "refused", int(refused.sum()), "of", len(same))
            assert refused.mean() <= 0.01, refused.mean()
            same |= refused
        assert same.mean() >= (1.0 if real == "double" else 0.999), np.flatnonzero(~same)[:5]
        ok = (got.status == 0) & (want.status == 0)
        err = np.abs(got.values[0][ok] - want.value[ok]) / np.maximum(1.0, np.abs(want.value[ok]))
        err = err.max(-1)
        # Where C's answer differs, it may be a mode NumPy's global solve missed: then it
        # is a true solution (its IK gives theta1 back) nearer previous than NumPy's.
        idx = np.flatnonzero(ok)[err > tol]
        if idx.size:
            p6 = top_pose6_principal(kin, b[idx])
            back = kin.top_ik(got.values[0][idx][:, 2:5])
            true = (back.status == 0) & (np.abs(back.value - a[idx]).max(-1) < 1e-6)
            nearer = kin.top_distance(got.values[0][idx], p6) < kin.top_distance(
                want.value[idx], p6
            )
            missed = true & nearer
            print(real, "NumPy missed the nearest mode on", int(missed.sum()), "rows")
            assert missed.sum() <= 1e-3 * len(ok)
            err[np.flatnonzero(err > tol)[missed]] = 0.0
        if real == "double":
            assert err.max() < tol, err.max()
        else:
            # Float polishes each mode to |J^-1 D| <= 1e-4 rad: where the FK is ill-
            # conditioned (low q_z, near type II) that is 0.03 mm / 1e-3 rad (9 rows).
            assert (err > tol).mean() <= 2e-3 and err.max() < 0.05, np.sort(err)[-10:]
