"""Bottom fk(ik(x)) == x over the bottom's whole reachable set, every backend.

The other round trips sample the whole robot in a box around home (+-90 mm, +-0.4 rad);
the bottom reaches much farther (default geometry: p_y from -290 to +420 mm, phi from
-1.2 to +3.1 rad). reference.sample_bottom_workspace samples all of it, uniformly inside
every limit, plus the stroke ends and the type-II singularity (the 5 % of a uniform
sample with the largest condition number; no margin: the bound below grows with it).

Compared against: the pose x the actuators came from, within what x's conditioning
allows: |error| <= 4 cond eps S (S the reach of bottom_box, eps the precision's), the
first-order error of a backward-stable solve. Measured: at most 0.065 of it in double,
0.053 in float. Without and with a previous state (x moved by 2.5 um / 25 urad).
"""

import numpy as np
import pytest

from kinegen import cbuild, paths
from kinegen import reference as ref

# Float may refuse (SINGULAR) where its a-posteriori test cannot certify the answer
# (tests/test_c_float_certified.py): measured here 0.7 % uniform, 2.3 % at the strokes,
# 19 % in the singular region; tolerated up to these shares. Double and NumPy: none.
FLOAT_REFUSAL = {"uniform": 0.02, "stroke": 0.03, "singular": 0.25}
EPS = {"numpy": np.finfo(np.float64).eps, "double": np.finfo(np.float64).eps}
EPS["float"] = float(np.finfo(np.float32).eps)
ROWS = {"uniform": 2000, "stroke": 400, "singular": 1000}
TICK = np.array([0.0025, 0.0025, 2.5e-5])


@pytest.fixture(scope="module")
def c_builds(tmp_path_factory):
    if cbuild.find_compiler() is None:
        pytest.skip("no C compiler found")
    folder = paths.GENERATED / "paper_table1" / "c"
    tmp = tmp_path_factory.mktemp("bottom_ws")
    return {
        real: cbuild.load(cbuild.compile_shared(folder, tmp / real, real=real), "paper_table1")
        for real in ("double", "float")
    }


def _cond(kin, d, x):
    jac = kin.bottom_jacobian(d, x)[0]
    return np.linalg.cond(jac * np.r_[1.0, 1.0, kin.METRIC_B][:, None])


def _error(kin, got, x):
    """Per row, in mm (phi by the metric's |b|)."""
    dphi = np.angle(np.exp(1j * (got[:, 2] - x[:, 2])))
    return np.maximum(np.abs(got[:, :2] - x[:, :2]).max(-1), kin.METRIC_B * np.abs(dphi))


@pytest.mark.parametrize("region", list(ROWS))
def test_bottom_round_trip_on_the_whole_reachable_set(robot, c_builds, region):
    kin = robot.kin
    rng = np.random.default_rng(23)
    x = ref.sample_bottom_workspace(robot, ROWS[region], rng, region)
    assert len(x) == ROWS[region]
    lo, hi = ref.bottom_box(robot.geometry)
    reach = float(np.abs(np.r_[lo[:2], hi[:2]]).max())
    d = kin.bottom_ik(x).value
    cond = _cond(kin, d, x)
    previous = x + rng.uniform(-1.0, 1.0, x.shape) * TICK
    for backend in ("numpy", "double", "float"):
        for prev in (None, previous):
            if backend == "numpy":
                r = kin.bottom_fk(d) if prev is None else kin.bottom_fk(d, prev)
                status, value = r.status, r.value
            else:
                c = c_builds[backend]
                args = (d,) if prev is None else (d, prev)
                b = c.batch("bottom_fk" if prev is None else "bottom_fk_nearest", *args)
                status, value = b.status, b.values[0]
            ok = status == 0
            refused = 1.0 - ok.mean()
            allowed = FLOAT_REFUSAL[region] if backend == "float" else 0.0
            where = (backend, region, prev is not None)
            assert refused <= allowed, (where, refused)
            bound = 4.0 * cond * EPS[backend] * reach
            err = _error(kin, value[ok], x[ok])
            worst = np.argmax(err / bound[ok]) if ok.any() else 0
            assert (err <= bound[ok]).all(), (where, err[worst], bound[ok][worst])
