"""Forward kinematics against independent numeric solves (scipy), both geometries.

Bottom: scipy.optimize.least_squares on the three circle equations of kinegen.reference
from many starts finds the real assembly modes; every one must be among fk_all's.
Top: scipy.optimize.root on the leg closures written from ROBOT.md.
"""

import numpy as np

from kinegen import reference as ref


def test_bottom_fk_all_contains_every_scipy_mode(any_robot, rng):
    r = any_robot
    g = r.geometry
    poses = ref.sample_poses(r, 6, rng)
    for pose in poses:
        d = r.bottom.ik(pose[:3])
        modes, valid, status = r.bottom.fk_all(d)
        assert status == 0
        ours = modes[valid]
        for m in ours:  # each reported mode closes the loops (independent model)
            assert np.abs(ref.bottom_residuals(g, d, m)).max() < 1e-9
        theirs = ref.scipy_bottom_modes(g, d, rng, starts=50)
        assert theirs, "scipy found no mode"
        for x in theirs:
            dist = np.abs(ours - x)
            dist[:, 2] = np.abs((dist[:, 2] + np.pi) % (2 * np.pi) - np.pi)
            assert dist.max(axis=1).min() < 1e-6, f"scipy mode {x} missing from {ours}"
        assert any(np.abs(m - pose[:3]).max() < 1e-9 for m in ours)


def test_top_fk_matches_scipy_root(any_robot, rng):
    r = any_robot
    g = r.geometry
    poses = ref.sample_poses(r, 40, rng)
    q = r.ik(poses)
    for pose, qi in zip(poses, q, strict=True):
        theta1 = qi[3:]
        x0 = np.r_[0.0, 0.0, r.home[3], 0.0, 0.0, 0.0, r.kin.HOME_THETA2]
        sol = ref.scipy_top_fk(g, theta1, x0)
        ours = r.kin.top_fk6(theta1)
        assert ours.status == 0
        if np.abs(sol.fun).max() < 1e-8 and abs(sol.x[5]) < np.pi / 2:
            assert np.abs(sol.x[:6] - ours.value).max() < 1e-7
        assert np.abs(ours.value[2:5] - pose[3:]).max() < 1e-9
