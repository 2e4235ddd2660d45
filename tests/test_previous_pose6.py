"""The previous state's parasitic terms, as the nearest-previous metric compares them.

fk(q, previous) measures ROBOT.md's metric over all six pose values, so a previous
(q_z, psi_x, psi_y) first gets its q_x, q_y, psi_z (plain/top_terms.py
top_pose6_principal, its C twin in plain/top_tracking.c). Until this test, both used the
symmetric design's tan psi_z = -s_x s_y / (c_x + c_y): on a per-leg geometry that put the
previous state's S joints up to 0.5 mm off their leg planes, and fk_nearest returned
another assembly mode as OK where two modes lie within that of each other (found on a
calibrated-like geometry: 3 of 600 cone-edge and 2 of 600 near-singular rows with previous
25 um from the truth;
here 5 of 1,600 on examples/per_leg.toml, up to 0.015 mm or rad off, with previous 2.5 um
from the truth).

Compared against: the independent model's leg planes (reference.py), and the true pose
the actuators came from (fk of ik).
"""

import numpy as np
import pytest

from kinegen import cbuild, render
from kinegen import reference as ref
from kinegen.plain.top_terms import top_pose6_principal

# A previous state 2.5 um and 25 urad from the truth: below the modes' separation on
# these rows once the metric is right. Near the cone edge two modes can lie 16 um apart
# (a twin, 6 um in q_z and 0.24 mrad in psi_y); a previous state ten times farther
# can be nearer the twin, and fk_nearest rightly returns it there.
TICK = np.array([0.0025, 2.5e-5, 2.5e-5])


def _in_leg_planes(g, pose6):
    offsets = [ref.leg_plane_offsets(ref.platform_points(g, p), g) for p in pose6]
    return np.abs(np.array(offsets)).max(-1)


@pytest.mark.parametrize("region", ["uniform", "cone", "tilt"])
def test_previous_pose6_lies_in_the_leg_planes(any_robot, region):
    """Every leg's S joint in its plane (the independent model), psi_z principal; also
    for orientations beyond the working branch (cos psi_x + cos psi_y < 0), where psi_z
    takes the other root of Eq. 15 (previous states of other modes)."""
    kin, g = any_robot.kin, any_robot.geometry
    rng = np.random.default_rng(5)
    pose = ref.sample_top_workspace(any_robot, 200, rng, region)
    flipped = pose + np.array([0.0, np.pi, 0.0])  # cos psi_x < 0: the other branch
    for x in (pose, flipped):
        p6 = top_pose6_principal(kin, x)
        assert np.abs(p6[:, 5]).max() <= np.pi / 2
        np.testing.assert_array_equal(p6[:, 2:5], x)
        assert _in_leg_planes(g, p6).max() < 1e-9


@pytest.fixture(scope="module")
def per_leg_c_double(tmp_path_factory, per_leg_robot, descriptions):
    if cbuild.find_compiler() is None:
        pytest.skip("no C compiler found")
    tmp = tmp_path_factory.mktemp("per_leg_prev_c")
    for rel, text in render.render_backend(descriptions("per_leg")[1], "c", "per_leg.toml").items():
        (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp / rel).write_text(text)
    return cbuild.load(cbuild.compile_shared(tmp / "c", tmp / "build"), "per_leg")


@pytest.mark.parametrize("region", ["uniform", "cone", "tilt", "low"])
def test_nearest_previous_returns_the_true_mode_per_leg(per_leg_robot, per_leg_c_double, region):
    """fk(ik(x), previous = x moved by TICK) == x, NumPy and C double, per-leg geometry."""
    kin = per_leg_robot.kin
    rng = np.random.default_rng(17)
    x = ref.sample_top_workspace(per_leg_robot, 400, rng, region)
    theta1 = kin.top_ik(x).value
    previous = x + rng.uniform(-1.0, 1.0, x.shape) * TICK
    got = kin.top_fk(theta1, previous)
    assert (got.status == 0).all()
    np.testing.assert_allclose(got.value, x, atol=1e-7)
    c = per_leg_c_double.batch("top_fk_nearest", theta1, previous)
    assert (c.status == 0).all()
    np.testing.assert_allclose(c.values[0], x, atol=1e-7)


def test_previous_pose6_where_every_psi_z_closes_the_planes(any_robot):
    """psi_x = 0, psi_y = pi (upside down): A = B = 0, the derived psi_z is 0 / 0; the
    answer is finite, pi / 2 as before, and still in the leg planes (the independent
    model), without a RuntimeWarning (NumPy) and with C's status (test_c_sanitize)."""
    kin, g = any_robot.kin, any_robot.geometry
    pose = np.array([[250.0, 0.0, np.pi], [200.0, np.pi, 0.0]])
    with np.errstate(all="raise"):
        p6 = top_pose6_principal(kin, pose)
    assert np.isfinite(p6).all()
    assert _in_leg_planes(g, p6).max() < 1e-9
