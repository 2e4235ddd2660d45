"""The float C build's top FK answers with the right mode or refuses, never with its twin.

Near a type-II singularity or an S-joint cone edge two assembly modes meet; float
polishes modes to about 1e-4 rad and merges or misses two closer than ~1e-3 rad, and a
choice between them guesses (before the isolation test, 34 of 15,000 whole-workspace
fk_nearest answers were the twin, up to 0.35 mm and 0.13 rad off). Compared against:
the NumPy backend (double, every mode from the degree-16 resultant), on the whole
reachable workspace (uniform, low q_z, tilt and cone edges, type-II singular region)
with the previous state one 500 mm/s, 5 rad/s tick from the true pose, and with
previous states placed next to every mode, working or not. Every float OK must be
NumPy's answer within float's accuracy; float may refuse (SINGULAR, AMBIGUOUS, or a
limit or rule test that rounding tips at an edge), on a bounded share.
"""

import numpy as np
import pytest

from kinegen import cbuild, paths
from kinegen.reference import sample_top_workspace
from kinegen.robot import Robot

pytestmark = pytest.mark.skipif(cbuild.find_compiler() is None, reason="no C compiler found")

REGIONS = ("uniform", "low", "tilt", "cone", "singular")
PER_REGION = 1000
TICK = np.array([0.5, 5e-3, 5e-3])  # mm, rad: one 1 kHz tick at 500 mm/s, 5 rad/s
# float's accuracy away from twins (measured: q_z 0.004 mm, psi 1.4e-4 rad at most);
# a twin is 0.01-0.35 mm / 4e-4-0.13 rad away
Q_TOL, PSI_TOL = 0.02, 1e-3
# measured refusals (SINGULAR) per region, percent: uniform 0.9, low 2.9, tilt 1.9,
# cone 11.8, singular 17.6; bounded so that the test also fails if float refuses more
MAX_REFUSED = {"uniform": 0.02, "low": 0.05, "tilt": 0.04, "cone": 0.15, "singular": 0.25}


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    robot = Robot.default()
    folder = paths.GENERATED / "paper_table1" / "c"
    so = cbuild.compile_shared(folder, tmp_path_factory.mktemp("ftop"), real="float")
    return robot, cbuild.load(so, "paper_table1")


# Without previous, rule 4 takes the working mode and a twin merged into it lies within
# the twins' separation: the bound of tests/test_c_top_fk_all.py (measured 0.023 mm).
NO_PREVIOUS_TOL = 0.05


def _wrong(got, want, q_tol=Q_TOL, psi_tol=PSI_TOL):
    dq = np.abs(got[:, 0] - want[:, 0])
    dpsi = np.abs(np.angle(np.exp(1j * (got[:, 1:] - want[:, 1:])))).max(-1)
    return (dq > q_tol) | (dpsi > psi_tol)


@pytest.mark.parametrize("region", REGIONS)
def test_float_top_fk_nearest_on_the_whole_workspace(setup, region):
    robot, c = setup
    kin, rng = robot.kin, np.random.default_rng(REGIONS.index(region) + 40)
    x = sample_top_workspace(robot, PER_REGION, rng, region)
    assert len(x) == PER_REGION
    theta1 = kin.top_ik(x).value
    previous = x + rng.uniform(-1.0, 1.0, x.shape) * TICK
    want = kin.top_fk(theta1, previous)
    for name, args, ref, tol in (
        ("top_fk_nearest", (theta1, previous), want, (Q_TOL, PSI_TOL)),
        ("top_fk", (theta1,), kin.top_fk(theta1), (NO_PREVIOUS_TOL, NO_PREVIOUS_TOL)),
    ):
        got = c.batch(name, *args)
        ok = got.status == 0
        assert (ref.status[ok] == 0).all(), (name, "float OK where NumPy refuses")
        wrong = _wrong(got.values[0][ok], ref.value[ok], *tol)
        assert not wrong.any(), (name, got.values[0][ok][wrong][:3], ref.value[ok][wrong][:3])
        refused = ((got.status != 0) & (ref.status == 0)).mean()
        assert refused <= MAX_REFUSED[region], (name, refused)


def test_float_top_fk_nearest_next_to_every_mode(setup):
    """previous 0.3 mm / 0.002 rad from each real mode (NumPy's), near the edges where
    modes meet: the float answer is the mode nearest previous, or a refusal."""
    robot, c = setup
    kin, rng = robot.kin, np.random.default_rng(47)
    x = np.concatenate([sample_top_workspace(robot, 150, rng, r) for r in ("cone", "singular")])
    theta1 = kin.top_ik(x).value
    modes, valid, _ = kin.top_fk_all(theta1)
    row, slot = np.nonzero(valid)
    previous = modes[row, slot] + rng.normal(0.0, 1.0, (row.size, 3)) * [0.3, 2e-3, 2e-3]
    want = kin.top_fk(theta1[row], previous)
    got = c.batch("top_fk_nearest", theta1[row], previous)
    ok = got.status == 0
    assert ok.sum() > 200, ok.sum()  # not vacuous: many non-working modes are in limits
    assert (want.status[ok] == 0).all()
    wrong = _wrong(got.values[0][ok], want.value[ok])
    assert not wrong.any(), (wrong.sum(), got.values[0][ok][wrong][:3], want.value[ok][wrong][:3])
