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
