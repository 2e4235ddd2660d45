"""IK then FK over random reachable poses, checked against the independent model.

Compares: the generated NumPy IK/FK with each other, and both with kinegen.reference
(ROBOT.md's geometry written out by hand). The paper reports 0.322 mm / 0.393 deg.
"""

import numpy as np

from kinegen import reference as ref


def test_ik_then_fk_recovers_10000_poses(robot, rng):
    pose = ref.sample_poses(robot, 10000, rng)
    q = robot.ik(pose)
    back = robot.fk(q)
    err = np.abs(back - pose)
    assert err[:, [0, 1, 3]].max() <= 1e-9  # mm
    assert err[:, [2, 4, 5]].max() <= 1e-9  # rad


def test_fk_with_previous_recovers_poses(robot, rng):
    pose = ref.sample_poses(robot, 2000, rng)
    q = robot.ik(pose)
    nearby = pose + rng.normal(scale=[1.0, 1.0, 0.01, 1.0, 0.01, 0.01], size=pose.shape)
    back = robot.fk(q, previous=nearby)
    assert np.abs(back - pose).max() <= 1e-9


def test_ik_satisfies_the_independent_model(robot, rng):
    g = robot.geometry
    pose = ref.sample_poses(robot, 300, rng)
    q = robot.ik(pose)
    six = np.column_stack([robot.parasitic(pose)[:, :2], pose[:, 3:], robot.parasitic(pose)[:, 2]])
    full = robot.kin.top_ik_full(pose[:, 3:]).value
    for qi, pi, si, th in zip(q, pose, six, full, strict=True):
        assert np.abs(ref.bottom_residuals(g, qi[:3], pi[:3])).max() < 1e-9
        legs = ref.leg_points(g, th[:3], th[3:])
        plat = ref.platform_points(g, si)
        assert np.abs(legs - plat).max() < 1e-9  # the loop closes (Eq. 16)
        assert np.abs(ref.leg_plane_offsets(plat)).max() < 1e-9  # parasitic terms right


def test_second_geometry_round_trip(asym_robot, rng):
    r = asym_robot
    pose = ref.sample_poses(r, 3000, rng)
    back = r.fk(r.ik(pose))
    assert np.abs(back - pose).max() <= 1e-9
    g = r.geometry
    q = r.ik(pose[:50])
    for qi, pi in zip(q, pose[:50], strict=True):
        assert np.abs(ref.bottom_residuals(g, qi[:3], pi[:3])).max() < 1e-9
