"""A pose angle beyond POSE_ANGLE_MAX (64 rad) is BAD_INPUT in the IK and the pose maps
(parasitic, transform, needle_tip, jacobian, singularity; for the last two also the
active angles theta_i1 of q), in C (double and float) and NumPy alike (issue 14: beyond
~200 rad libm's exact argument reduction made the IK's worst case on a Cortex-M4F three
times its mean, and the pose maps' ten times theirs). Compared: the C status of
each row against NumPy's, and both against the rule itself; rows just inside the bound
must not be refused for it, and a refused row's outputs stay untouched (NaN)."""

import numpy as np
import pytest

from kinegen import cbuild, paths
from kinegen.arrays import ArrayInputError
from kinegen.robot import Robot
from kinegen.status import CODE

pytestmark = pytest.mark.skipif(cbuild.find_compiler() is None, reason="no C compiler found")

FOLDER = paths.GENERATED / "paper_table1" / "c"
ANGLES = [63.9, -63.9, 64.0, 64.001, -64.001, 65.0, 200.0, -1e3, 1e10, -1e30]


@pytest.fixture(scope="module", params=["double", "float"])
def c(request, tmp_path_factory):
    tmp = tmp_path_factory.mktemp(f"c_angles_{request.param}")
    return cbuild.load(cbuild.compile_shared(FOLDER, tmp, real=request.param), "paper_table1")


def _rows(kin, positions):
    """Home with each angle of ANGLES at each (6-pose) position in positions."""
    home = np.asarray(kin.HOME_POSE, dtype=float)
    rows = []
    for j in positions:
        for a in ANGLES:
            p = home.copy()
            p[j] = a
            rows.append(p)
    return np.array(rows)


@pytest.mark.parametrize(
    "name, positions, cols",
    [
        ("ik", (2, 4, 5), slice(None)),
        ("bottom_ik", (2,), slice(0, 3)),
        ("top_ik", (1, 2), slice(3, 6)),
        ("top_ik_full", (1, 2), slice(3, 6)),
    ],
)
def test_pose_angle_bound(c, name, positions, cols):
    kin = Robot.default().kin
    pose6 = _rows(kin, [p if cols.start is None else p + cols.start for p in positions])
    pose = pose6[:, cols]
    angle = np.abs(pose6[:, [2, 4, 5]]).max(-1)
    r = c.batch(name, pose)
    numpy_status = getattr(kin, name)(pose).status
    np.testing.assert_array_equal(r.status, numpy_status)
    beyond = angle > 64.0
    assert (r.status[beyond] == CODE["BAD_INPUT"]).all()
    assert (r.status[~beyond] != CODE["BAD_INPUT"]).all()
    assert np.isnan(r.values[0][beyond]).all()


# The pose maps (issue 14): the same rule on every angle input they take sin/cos of, so
# that their worst case on the target is not libm's argument reduction of a hostile
# angle. NumPy has no status for them: a row beyond the bound is ArrayInputError, and
# with nan_rows=True a NaN row, which is what C's BAD_INPUT (outputs untouched) says.
def _rows_of(base, positions):
    """base with each angle of ANGLES at each position in positions."""
    base = np.asarray(base, dtype=float)
    out = []
    for j in positions:
        for a in ANGLES:
            x = base.copy()
            x[j] = a
            out.append(x)
    return np.array(out)


def _beyond(x, positions):
    return np.abs(x[:, list(positions)]).max(-1) > 64.0


def _as_built(c, x):
    """x rounded to the library's scalar type (float rows as the float C sees them)."""
    return np.asarray(x, dtype=c.dtype).astype(float)


def _check(c, r, numpy_values, beyond, ok_status=(CODE["OK"],)):
    """C's status per row against the rule and NumPy's NaN rows (nan_rows=True) against
    both; refused rows' outputs untouched (NaN), rows just inside answered."""
    np.testing.assert_array_equal(r.status == CODE["BAD_INPUT"], beyond)
    numpy_refused = np.isnan(numpy_values.reshape(len(beyond), -1)).all(-1)
    np.testing.assert_array_equal(numpy_refused, beyond)
    assert np.isin(r.status[~beyond], ok_status).all()
    for v in r.values:
        assert np.isnan(v[beyond]).all()


MAP_TOL = {"double": 1e-9, "float": 2e-3}  # mm or 1 (entries of T); float: eps x 300 mm


@pytest.mark.parametrize("name", ["parasitic", "transform", "needle_tip"])
def test_pose_map_angle_bound(c, name):
    robot = Robot.default()
    positions = (4, 5) if name == "parasitic" else (2, 4, 5)  # C's parasitic: top pose
    pose6 = _rows_of(robot.kin.HOME_POSE, positions)
    pose = _as_built(c, pose6[:, 3:] if name == "parasitic" else pose6)
    beyond = _beyond(pose6, positions)
    r = c.batch(name, pose)
    ref = getattr(robot, name)(pose, nan_rows=True).reshape(len(pose), -1)
    _check(c, r, ref, beyond)
    np.testing.assert_allclose(r.values[0][~beyond], ref[~beyond], rtol=0, atol=MAP_TOL[c.real])
    # Without nan_rows a row beyond the bound is refused by name; rows inside answered.
    with pytest.raises(ArrayInputError, match=rf"{name}: pose: row \(\d+,\) has an angle"):
        getattr(robot, name)(pose)
    getattr(robot, name)(pose[~beyond])


@pytest.mark.parametrize("name", ["jacobian", "singularity"])
@pytest.mark.parametrize("which", ["pose", "q"])
def test_jacobian_angle_bound(c, name, which):
    """Pose angles (phi, psi_x, psi_y) and the active angles theta_i1 of q: both are
    taken sin/cos of by the Jacobian kernels."""
    robot = Robot.default()
    kin = robot.kin
    if which == "pose":
        pose = _as_built(c, _rows_of(kin.HOME_POSE, (2, 4, 5)))
        q = np.tile(kin.HOME_ACTUATORS, (len(pose), 1))
        beyond = _beyond(pose, (2, 4, 5))
    else:
        q = _as_built(c, _rows_of(kin.HOME_ACTUATORS, (3, 4, 5)))
        pose = np.tile(kin.HOME_POSE, (len(q), 1))
        beyond = _beyond(q, (3, 4, 5))
    r = c.batch(name, q, pose)
    j_pose, _, dets = robot.jacobian(q, pose, nan_rows=True)
    # A finite row inside the bound is answered; jacobian may say SINGULAR there (q and
    # pose are not each other's here), never BAD_INPUT.
    _check(c, r, dets, beyond, (CODE["OK"], CODE["SINGULAR"]))
    got_dets = r.values[0] if name == "singularity" else r.values[2]
    ok = ~beyond & (r.status == CODE["OK"])
    assert ok.sum() >= 1
    scale = np.maximum(1.0, np.abs(dets[ok]).max(-1, keepdims=True))
    err = np.abs(got_dets[ok] - dets[ok]) / scale
    assert err.max() < (1e-9 if c.real == "double" else 1e-3)
    with pytest.raises(ArrayInputError, match=rf"jacobian: {which}: row \(\d+,\) has an angle"):
        robot.jacobian(q, pose)
    robot.jacobian(q[~beyond], pose[~beyond])
