"""An independent numeric model of the robot, written from docs/conventions.md with NumPy only.

Tests and `kinegen build` compare the derived, generated code with this: it shares no code
with derivation/ or the templates, so a sign error in either shows up here.
"""

import numpy as np

ALPHA = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])


def rot2(phi):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def rxyz(px, py, pz):
    cx, sx, cy, sy, cz, sz = np.cos(px), np.sin(px), np.cos(py), np.sin(py), np.cos(pz), np.sin(pz)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rx @ ry @ rz


def bottom_joints(g, pose):
    """(B_i, s_i-free) platform joints B_i (3, 2) of one bottom pose."""
    p, phi = np.asarray(pose[:2]), pose[2]
    return np.array([p + rot2(phi) @ np.asarray(b) for b in g.bottom.platform_joints])


def bottom_residuals(g, d, pose):
    """|B_i - (a_i + d_i u)| - rho_i for one bottom configuration (mm)."""
    u = np.asarray(g.bottom.rail_direction)
    B = bottom_joints(g, pose)
    s = np.array(
        [np.asarray(a) + di * u for a, di in zip(g.bottom.slider_reference, d, strict=True)]
    )
    return np.linalg.norm(B - s, axis=1) - np.asarray(g.bottom.rod_lengths)


def leg_points(g, theta1, theta2):
    """Spherical joints O_i3 (3, 3) in {b} from the joint angles (Eq. 24's convention)."""
    t = g.top
    out = []
    for a, t1, t2 in zip(ALPHA, theta1, theta2, strict=True):
        e = np.array([np.cos(a), np.sin(a), 0.0])
        z = np.array([0.0, 0.0, 1.0])
        r1 = t.lower_link * (np.cos(t1) * e - np.sin(t1) * z)
        r2 = t.upper_link * (np.cos(t2) * e - np.sin(t2) * z)
        out.append(t.base_radius * e + r1 + r2)
    return np.array(out)


def platform_points(g, pose6):
    """O_i3 = q + R_bc R_z(alpha_i) (r_c, 0, 0) for pose6 = (q_x, q_y, q_z, psi_x, psi_y, psi_z)."""
    q = np.asarray(pose6[:3])
    R = rxyz(*pose6[3:])
    rc = g.top.platform_radius
    return np.array([q + R @ np.array([rc * np.cos(a), rc * np.sin(a), 0.0]) for a in ALPHA])


def leg_plane_offsets(points):
    """Distance of each O_i3 from its leg plane (must be 0)."""
    return np.array(
        [p @ np.array([-np.sin(a), np.cos(a), 0.0]) for p, a in zip(points, ALPHA, strict=True)]
    )


def sample_poses(robot, n, rng, box=None, max_cond=1e4):
    """n random poses that the robot's IK accepts within every limit.

    max_cond: a singularity margin: poses whose scaled pose-Jacobian condition number
    (Robot.conditioning) exceeds it are left out, since there IK -> FK is accurate only
    to about cond * eps * size. For the default geometry 1e4 keeps 99.997% of the
    reachable poses (max round-trip error 8e-11); the 3 in 1e5 beyond it reach 3e-10.
    None keeps them all.
    """
    lo, hi = box or (
        np.array([-90.0, -90.0, -0.4, 190.0, -0.4, -0.4]),
        np.array([90.0, 90.0, 0.4, 330.0, 0.4, 0.4]),
    )
    lo, hi = lo + np.r_[robot.home[:3], 0, 0, 0], hi + np.r_[robot.home[:3], 0, 0, 0]
    out = []
    while sum(len(x) for x in out) < n:
        pose = rng.uniform(lo, hi, size=(2 * n, 6))
        r = robot.ik(pose, check=False)
        ok = r.status == 0
        if max_cond is not None:
            cond = robot.conditioning(r.value[ok], pose[ok])
            ok[ok] = (cond < max_cond).all(-1)
        out.append(pose[ok])
    return np.concatenate(out)[:n]


def scipy_bottom_modes(g, d, rng, starts=80):
    """Distinct bottom poses closing the three loops, by least squares from many starts."""
    from scipy.optimize import least_squares

    found = []
    for _ in range(starts):
        x0 = np.r_[rng.uniform(-250, 250, 2), rng.uniform(-np.pi, np.pi)]
        sol = least_squares(lambda x: bottom_residuals(g, d, x), x0, xtol=1e-15, ftol=1e-15)
        if np.abs(sol.fun).max() < 1e-8:
            x = sol.x.copy()
            x[2] = (x[2] + np.pi) % (2 * np.pi) - np.pi
            if not any(np.abs(x - f).max() < 1e-6 for f in found):
                found.append(x)
    return found


def top_equations(g, theta1):
    """Unknowns x = (q_x, q_y, q_z, psi_x, psi_y, psi_z, theta_12, theta_22, theta_32)."""

    def f(x):
        return (leg_points(g, theta1, x[6:]) - platform_points(g, x[:6])).ravel()

    return f


def scipy_top_fk(g, theta1, x0):
    """scipy.optimize.root (Levenberg-Marquardt) on the nine top closure equations."""
    from scipy.optimize import root

    return root(top_equations(g, theta1), x0, method="lm", tol=1e-14)
