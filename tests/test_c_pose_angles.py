"""A pose angle beyond POSE_ANGLE_MAX (64 rad) is BAD_INPUT in the IK, in C (double and
float) and NumPy alike (issue 14: beyond ~200 rad libm's exact argument reduction made
the IK's worst case on a Cortex-M4F three times its mean). Compared: the C status of
each row against NumPy's, and both against the rule itself; rows just inside the bound
must not be refused for it, and a refused row's outputs stay untouched (NaN)."""

import numpy as np
import pytest

from kinegen import cbuild, paths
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
