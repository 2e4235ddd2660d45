"""Bottom FK with a previous state returns the assembly mode nearest to it, fast path
or not. Compared against: the nearest of every mode bottom_fk_all lists (the global
solve), chosen here by ROBOT.md's metric, for previous states near each mode (where the
Newton fast path answers) and far from all of them (where the global solve does).
"""

import numpy as np
import pytest

from kinegen import cbuild, paths


def _cases(kin, rng, n=3000):
    pose = np.c_[
        rng.uniform(-110, 90, n), rng.uniform(-180, 235, n), np.radians(rng.uniform(-60, 145, n))
    ]
    r = kin.bottom_ik(pose)
    d = r.value[r.status == 0]
    modes, valid, status = kin.bottom_fk_all(d)
    keep = status == 0
    return d[keep], modes[keep], valid[keep]


def _nearest(kin, modes, valid, previous):
    score = np.where(valid, kin.bottom_distance(np.nan_to_num(modes), previous[:, None, :]), np.inf)
    best = np.argmin(score, -1)
    return modes[np.arange(len(best)), best], np.sort(score, -1)


@pytest.fixture(scope="module")
def c_double(tmp_path_factory, robot):
    if cbuild.find_compiler() is None:
        pytest.skip("no C compiler found")
    folder = paths.GENERATED / "paper_table1" / "c"
    return cbuild.load(cbuild.compile_shared(folder, tmp_path_factory.mktemp("c")), "paper_table1")


@pytest.mark.parametrize("where", ["near_each_mode", "far"])
def test_nearest_equals_the_nearest_of_all_modes(robot, c_double, rng, where):
    kin = robot.kin
    d, modes, valid = _cases(kin, rng)
    n = d.shape[0]
    if where == "near_each_mode":
        # a random valid mode per row (the working one or any other), nudged
        pick = np.array([rng.choice(np.flatnonzero(v)) for v in valid])
        previous = modes[np.arange(n), pick] + rng.normal(0, [0.3, 0.3, 0.002], (n, 3))
    else:
        previous = np.c_[rng.uniform(-150, 150, (n, 2)), rng.uniform(-np.pi, np.pi, n)]
    expected, scores = _nearest(kin, modes, valid, previous)
    # a tie within the solvers' accuracy has no unique answer: left out, and counted
    clear = scores[:, 1] - scores[:, 0] > 1e-6 * (1 + scores[:, 0])
    assert clear.mean() > 0.99
    got = kin.bottom_fk(d, previous)
    assert (got.status[clear] == 0).all()
    err = np.abs(got.value - expected)
    err[:, 2] = np.abs(np.angle(np.exp(1j * (got.value[:, 2] - expected[:, 2]))))
    assert err[clear].max() < 1e-9, err[clear].max()
    c = c_double.batch("bottom_fk_nearest", d, previous)
    assert (c.status == got.status).all()
    assert np.abs(c.values[0][clear] - got.value[clear]).max() < 1e-9


@pytest.fixture(scope="module")
def c_float(tmp_path_factory):
    if cbuild.find_compiler() is None:
        pytest.skip("no C compiler found")
    folder = paths.GENERATED / "paper_table1" / "c"
    lib = cbuild.compile_shared(folder, tmp_path_factory.mktemp("cf"), real="float")
    return cbuild.load(lib, "paper_table1")


def _between(kin, modes, valid, rng):
    """Rows with two modes or more and previous on the segment from one mode towards
    another, 40-49 % of the way (phi along the wrapped difference): the nearest is the
    first, while Newton from there may well reach the second (a certificate that proves
    too much picks it)."""
    two = valid.sum(-1) >= 2
    idx = np.flatnonzero(two)
    a = np.array([rng.choice(np.flatnonzero(valid[i])) for i in idx])
    b = np.array(
        [
            rng.choice(np.setdiff1d(np.flatnonzero(valid[i]), [j]))
            for i, j in zip(idx, a, strict=True)
        ]
    )
    ma, mb = modes[idx, a], modes[idx, b]
    delta = mb - ma
    delta[:, 2] = np.angle(np.exp(1j * delta[:, 2]))
    f = rng.uniform(0.4, 0.49, len(idx))[:, None]
    return two, ma + f * delta


@pytest.mark.parametrize("where", ["tick", "near_each_mode", "far", "between"])
def test_float_nearest_is_the_nearest_of_all_modes(robot, c_float, rng, where):
    """The float C (its fast path's full Kantorovich radius and early-stopping Newton,
    issue 14) against the same global answer: every OK row is the nearest mode within
    float's accuracy; a refusal (SINGULAR near a type-II singularity) is allowed, rare."""
    kin = robot.kin
    d, modes, valid = _cases(kin, rng)
    n = d.shape[0]
    working = kin.bottom_fk(d)
    if where == "tick":  # previous one 1 kHz tick of tracking away from the working mode
        ok = working.status == 0
        d, modes, valid = d[ok], modes[ok], valid[ok]
        n = d.shape[0]
        previous = working.value[ok] + rng.normal(0, [0.5, 0.5, 0.005], (n, 3))
    elif where == "near_each_mode":
        pick = np.array([rng.choice(np.flatnonzero(v)) for v in valid])
        previous = modes[np.arange(n), pick] + rng.normal(0, [0.3, 0.3, 0.002], (n, 3))
    elif where == "between":
        keep, previous = _between(kin, modes, valid, rng)
        d, modes, valid = d[keep], modes[keep], valid[keep]
    else:
        previous = np.c_[rng.uniform(-150, 150, (n, 2)), rng.uniform(-np.pi, np.pi, n)]
    expected, scores = _nearest(kin, modes, valid, previous)
    # float resolves the metric to ~1e-3 mm^2 here; ties closer than that are left out
    clear = scores[:, 1] - scores[:, 0] > 1e-2 * (1 + scores[:, 0])
    assert clear.mean() > 0.95
    c = c_float.batch("bottom_fk_nearest", d, previous)
    ok = (c.status == 0) & clear
    assert ok.sum() > 0.97 * clear.sum()
    assert np.isin(c.status, [0, 4]).all()  # OK or SINGULAR, nothing else
    err = np.abs(c.values[0][ok] - expected[ok])
    err[:, 2] = np.abs(np.angle(np.exp(1j * (c.values[0][ok, 2] - expected[ok, 2]))))
    assert err.max() < 5e-3, err.max()  # mm, rad: the same mode, at float's accuracy


def test_previous_phi_beyond_the_pose_bound_is_wrapped(robot, c_double, c_float):
    """previous's phi up to PREVIOUS_ANGLE_MAX is taken modulo 2 pi (Newton starts from it
    wrapped beyond POSE_ANGLE_MAX, issue 14): the same answer as the wrapped previous."""
    kin = robot.kin
    d = np.asarray(kin.HOME_ACTUATORS[:3], dtype=float)[None]
    prev = np.asarray(kin.HOME_POSE[:3], dtype=float)[None] + np.array([[0.4, -0.3, 0.004]])
    far = prev.copy()
    far[0, 2] += 2 * np.pi * 1000  # ~6283 rad, within PREVIOUS_ANGLE_MAX
    ref = kin.bottom_fk(d, prev)
    assert ref.status[0] == 0
    got = kin.bottom_fk(d, far)
    assert got.status[0] == 0
    np.testing.assert_allclose(got.value, ref.value, atol=1e-9)
    got = c_double.batch("bottom_fk_nearest", d, far)
    assert got.status[0] == 0
    np.testing.assert_allclose(got.values[0], ref.value, atol=1e-9)
    got = c_float.batch("bottom_fk_nearest", d, far)
    assert got.status[0] == 0
    np.testing.assert_allclose(got.values[0], ref.value, atol=2e-3)
