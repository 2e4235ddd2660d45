"""Forward kinematics against independent numeric solves (scipy), both geometries.

Bottom: scipy.optimize.least_squares on the three circle equations of tests/reference.py
from many starts finds the real assembly modes; every one must be among fk_all's.
Top: scipy.optimize.root on the leg closures written from ROBOT.md.
"""

import numpy as np
from scipy.optimize import least_squares, root

import reference as ref


def _scipy_bottom_modes(g, d, rng, starts=80):
    found = []
    for _ in range(starts):
        x0 = np.r_[rng.uniform(-250, 250, 2), rng.uniform(-np.pi, np.pi)]
        sol = least_squares(lambda x: ref.bottom_residuals(g, d, x), x0, xtol=1e-15, ftol=1e-15)
        if np.abs(sol.fun).max() < 1e-8:
            x = sol.x.copy()
            x[2] = (x[2] + np.pi) % (2 * np.pi) - np.pi
            if not any(np.abs(x - f).max() < 1e-6 for f in found):
                found.append(x)
    return found


def test_bottom_fk_all_contains_every_scipy_mode(any_robot, rng):
    r = any_robot
    g = r.geometry
    poses = ref.sample_poses(r, 12, rng)
    for pose in poses:
        d = r.bottom.ik(pose[:3])
        modes, valid, status = r.bottom.fk_all(d)
        assert status == 0
        ours = modes[valid]
        for m in ours:  # each reported mode closes the loops (independent model)
            assert np.abs(ref.bottom_residuals(g, d, m)).max() < 1e-9
        theirs = _scipy_bottom_modes(g, d, rng)
        assert theirs, "scipy found no mode"
        for x in theirs:
            dist = np.abs(ours - x)
            dist[:, 2] = np.abs((dist[:, 2] + np.pi) % (2 * np.pi) - np.pi)
            assert dist.max(axis=1).min() < 1e-6, f"scipy mode {x} missing from {ours}"
        assert any(np.abs(m - pose[:3]).max() < 1e-9 for m in ours)


def _top_equations(g, theta1):
    """Unknowns: (q_x, q_y, q_z, psi_x, psi_y, psi_z) and theta_i2: 9 equations."""

    def f(x):
        pose6, theta2 = x[:6], x[6:]
        return (ref.leg_points(g, theta1, theta2) - ref.platform_points(g, pose6)).ravel()

    return f


def test_top_fk_matches_scipy_root(any_robot, rng):
    r = any_robot
    g = r.geometry
    poses = ref.sample_poses(r, 40, rng)
    q = r.ik(poses)
    for pose, qi in zip(poses, q, strict=True):
        theta1 = qi[3:]
        x0 = np.r_[0.0, 0.0, r.home[3], 0.0, 0.0, 0.0, r.kin.HOME_THETA2]
        sol = root(_top_equations(g, theta1), x0, method="lm", tol=1e-14)
        ours = r.kin.top_fk6(theta1)
        assert ours.status == 0
        if np.abs(sol.fun).max() < 1e-8 and abs(sol.x[5]) < np.pi / 2:
            assert np.abs(sol.x[:6] - ours.value).max() < 1e-7
        assert np.abs(ours.value[2:5] - pose[3:]).max() < 1e-9
