"""An independent numeric model of the robot, written from docs/conventions.md with NumPy only.

Tests and `kinegen build` compare the derived, generated code with this: it shares no code
with derivation/ or the templates, so a sign error in either shows up here.
"""

import math

import numpy as np

ALPHA = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])  # the paper's design


def leg_angles(g):
    """Per top leg (base angle alpha_i, platform angle beta_i, encoder zero o_i) [rad]."""
    t = g.top
    return (
        np.radians(t.base_angle_deg),
        np.radians(t.platform_angle_deg),
        np.radians(t.active_angle_zero_deg),
    )


def platform_joints(g):
    """c_i (3, 3) in {c}: r_c,i (cos beta_i, sin beta_i, 0)."""
    _, beta, _ = leg_angles(g)
    rc = np.asarray(g.top.platform_radius, float)
    return np.stack([rc * np.cos(beta), rc * np.sin(beta), np.zeros(3)], -1)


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
    """|B_i - (a_i + d_i u_i)| - rho_i for one bottom configuration (mm)."""
    b = g.bottom
    B = bottom_joints(g, pose)
    s = np.array(
        [
            np.asarray(a) + di * np.asarray(u)
            for a, di, u in zip(b.slider_reference, d, b.directions, strict=True)
        ]
    )
    return np.linalg.norm(B - s, axis=1) - np.asarray(g.bottom.rod_lengths)


def leg_points(g, theta1, theta2):
    """Spherical joints O_i3 (3, 3) in {b} from the joint angles (Eq. 24's convention);
    theta1 are the encoder readings (the physical angle is reading + o_i)."""
    t = g.top
    alpha, _, zero = leg_angles(g)
    out = []
    for i, (a, t1, t2) in enumerate(zip(alpha, theta1, theta2, strict=True)):
        e = np.array([np.cos(a), np.sin(a), 0.0])
        z = np.array([0.0, 0.0, 1.0])
        p1 = t1 + zero[i]
        r1 = t.lower_link[i] * (np.cos(p1) * e - np.sin(p1) * z)
        r2 = t.upper_link[i] * (np.cos(t2) * e - np.sin(t2) * z)
        out.append(t.base_radius[i] * e + r1 + r2)
    return np.array(out)


def platform_points(g, pose6):
    """O_i3 = q + R_bc c_i for pose6 = (q_x, q_y, q_z, psi_x, psi_y, psi_z)."""
    q = np.asarray(pose6[:3])
    R = rxyz(*pose6[3:])
    return np.array([q + R @ c for c in platform_joints(g)])


def leg_plane_offsets(points, g=None):
    """Distance of each O_i3 from its leg plane (must be 0); g None: the paper's legs."""
    alpha = ALPHA if g is None else leg_angles(g)[0]
    return np.array(
        [p @ np.array([-np.sin(a), np.cos(a), 0.0]) for p, a in zip(points, alpha, strict=True)]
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
        # MINPACK's Levenberg-Marquardt: the same modes as the default trust region
        # reflective method, several times faster on this small square system.
        sol = least_squares(
            lambda x: bottom_residuals(g, d, x), x0, method="lm", xtol=1e-15, ftol=1e-15
        )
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


def _platform_axis(pose):
    """z_c of top poses (q_z, psi_x, psi_y): R_x(psi_x) R_y(psi_y) e_z."""
    sx, cx, sy, cy = np.sin(pose[:, 1]), np.cos(pose[:, 1]), np.sin(pose[:, 2]), np.cos(pose[:, 2])
    return np.stack([sy, -sx * cy, cx * cy], -1)


def sample_top_workspace(robot, n, rng, region="uniform"):
    """n top poses (q_z, psi_x, psi_y) the top IK accepts inside every limit (rejection).

    region "uniform": uniform over q_z in (0, l_1 + l_2] and the tilt disk (psi_x, psi_y
    with tilt <= the limit); "low": q_z within 50 mm of the lowest reachable q_z (found
    from a uniform sample), the lower edge; "tilt": tilt within
    0.5 deg of its limit (no limit in the file: within 5 deg of the highest tilt a
    uniform sample reaches); "cone": some S joint within 0.5 deg of its cone; "singular":
    the 5 % of a uniform sample closest to the type-II singularity (largest condition
    number of the top pose Jacobian). No singularity margin: every accepted pose is kept.
    """
    kin, g = robot.kin, robot.geometry
    top_max = max(a + b for a, b in zip(g.top.lower_link, g.top.upper_link, strict=True))
    # no tilt limit in the file: sample up to 60 deg (the rules bound it anyway), and
    # the "tilt" edge is the highest tilt a uniform sample reaches (the cone bounds it)
    tilt_max = np.radians(60.0) if g.top.tilt_limit is None else g.top.tilt_limit
    band = np.radians(0.5)
    if region == "tilt" and g.top.tilt_limit is None:
        zc = _platform_axis(sample_top_workspace(robot, 2000, rng))
        tilt_max, band = float(np.arccos(zc[:, 2]).max()), np.radians(5.0)
    floor = 0.0
    if region == "low":
        floor = max(0.0, sample_top_workspace(robot, 2000, rng)[:, 0].min() - 10.0)
    out = []
    for _ in range(200):  # bounded: a region this geometry cannot reach returns short
        if sum(len(x) for x in out) >= n:
            break
        m = 20 * n
        hi = floor + 60.0 if region == "low" else top_max
        qz = rng.uniform(floor, hi, m)
        if region == "tilt":
            tilt = tilt_max - rng.uniform(0.0, band, m)
        else:
            tilt = tilt_max * np.sqrt(rng.uniform(0.0, 1.0, m))
        az = rng.uniform(-np.pi, np.pi, m)
        # z_c = R_x(psi_x) R_y(psi_y) e_z = (s_y, -s_x c_y, c_x c_y): tilt and azimuth.
        zc = np.stack([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)], -1)
        psi_y = np.arcsin(zc[:, 0])
        psi_x = np.arctan2(-zc[:, 1], zc[:, 2])
        pose = np.stack([qz, psi_x, psi_y], -1)
        r = kin.top_ik_full(pose)
        ok = r.status == 0
        if region == "cone":
            *_, link_c, _ = kin.top_ik_solution(pose[ok])
            cos_cone = (link_c * kin.HOME_LINK_C).sum(-1).min(-1)
            margin = np.arccos(np.clip(cos_cone, -1, 1))
            cone = np.pi if g.top.s_joint_cone is None else g.top.s_joint_cone
            near = cone - margin < np.radians(0.5)
            ok[ok] = near
        if region == "singular":
            pose_ok = pose[ok]
            jac = kin.top_jacobian(r.value[ok][:, :3], pose_ok)[0]  # as Robot.conditioning
            scaled = jac * np.r_[1.0, kin.METRIC_R_C, kin.METRIC_R_C][:, None] / kin.L_1
            cond = np.linalg.cond(scaled)
            keep = np.zeros(len(pose_ok), bool)
            keep[np.argsort(-cond)[: max(1, len(pose_ok) // 20)]] = True
            ok[ok] = keep
        out.append(pose[ok])
    return np.concatenate(out)[:n]


def bottom_box(g):
    """A box (lo, hi) holding every reachable bottom pose (p_x, p_y, phi): the sliders'
    travel widened by each rod and platform joint, phi over a full turn."""
    b = g.bottom
    reach = max(r + math.hypot(*p) for r, p in zip(b.rod_lengths, b.platform_joints, strict=True))
    ends = [
        np.add(a, np.multiply(d, u))
        for a, u, stroke in zip(b.slider_reference, b.directions, b.stroke, strict=True)
        for d in stroke
    ]
    lo, hi = np.min(ends, 0) - reach, np.max(ends, 0) + reach
    return np.r_[lo, -np.pi], np.r_[hi, np.pi]


def sample_bottom_workspace(robot, n, rng, region="uniform"):
    """n bottom poses (p_x, p_y, phi) the bottom IK accepts inside every limit (rejection).

    region "uniform": uniform over bottom_box (the whole reachable set, not a box around
    home); "stroke": some slider within 1 mm of a stroke end; "singular": the 5 % of a
    uniform sample closest to the type-II singularity (largest condition number of the
    bottom pose Jacobian, angular row scaled by |b|). No singularity margin.
    """
    kin = robot.kin
    lo, hi = bottom_box(robot.geometry)
    out = []
    for _ in range(200):  # bounded: a region this geometry cannot reach returns short
        if sum(len(x) for x in out) >= n:
            break
        pose = rng.uniform(lo, hi, (50 * n, 3))
        r = kin.bottom_ik(pose)
        ok = r.status == 0
        if region == "stroke":
            d = r.value[ok]
            ok[ok] = (np.minimum(d - kin.STROKE_MIN, kin.STROKE_MAX - d) < 1.0).any(-1)
        if region == "singular":
            jac = kin.bottom_jacobian(r.value[ok], pose[ok])[0]
            cond = np.linalg.cond(jac * np.r_[1.0, 1.0, kin.METRIC_B][:, None])
            keep = np.zeros(ok.sum(), bool)
            keep[np.argsort(-cond)[: max(1, ok.sum() // 20)]] = True
            ok[ok] = keep
        out.append(pose[ok])
    return np.concatenate(out)[:n]


def top_distance_residuals(g, theta1, theta2):
    """|O_i3 - O_j3| - |c_i - c_j| for the pairs (1,2), (1,3), (2,3) (mm), Eqs. 21-23."""
    pts = leg_points(g, theta1, theta2)
    c = platform_joints(g)
    return np.array(
        [
            np.linalg.norm(pts[i] - pts[j]) - np.linalg.norm(c[i] - c[j])
            for i, j in ((0, 1), (0, 2), (1, 2))
        ]
    )


def scipy_top_modes(g, theta1, grid=6, tol=1e-7):
    """Distinct passive-angle sets theta2 closing the three distances (Eqs. 21-23).

    scipy.optimize.root (hybr) from a grid^3 of starts over the torus, each solution
    wrapped to [-pi, pi) and deduplicated to ``tol`` rad.
    """
    from scipy.optimize import root

    found = []
    axis = -np.pi + (np.arange(grid) + 0.5) * 2 * np.pi / grid
    for x0 in np.stack(np.meshgrid(axis, axis, axis), -1).reshape(-1, 3):
        sol = root(lambda x: top_distance_residuals(g, theta1, x), x0, tol=1e-14)
        if np.abs(top_distance_residuals(g, theta1, sol.x)).max() < 1e-9:
            x = (sol.x + np.pi) % (2 * np.pi) - np.pi
            if not any(np.abs((x - f + np.pi) % (2 * np.pi) - np.pi).max() < tol for f in found):
                found.append(x)
    return np.array(found).reshape(-1, 3)
