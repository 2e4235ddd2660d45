"""Numbers the solvers need besides the kernels: limits, and the working mode at home.

docs/conventions.md defines the working mode as the mode of the home pose, so the signs the
solvers must keep (det A, det dD/dtheta_i2) and the S joints' home directions are
evaluated here, once, from the lowered kernels at the home pose.
"""

import math

import numpy as np
import sympy as sp

from kinegen.geometry import (
    HOME_MARGIN,
    GeometryError,
    geometry_scale,
    home_actuators,
    rail_sides,
)


def evaluate(kernel, **inputs):
    """Evaluate a lowered kernel numerically (float64) on named input arrays."""
    env = {}
    for port in kernel.inputs:
        for sym, v in zip(port.items, np.ravel(inputs[port.name]), strict=True):
            env[sym] = sp.Float(float(v), 17)
    for sym, expr in kernel.body:
        env[sym] = sp.Float(_number(expr, env), 17)
    return {
        port.name: np.array([_number(e, env) for e in port.items]).reshape(port.shape)
        for port in kernel.outputs
    }


def _number(expr, env):
    return float(sp.sympify(expr).xreplace(env).evalf(17))  # xreplace: no re-simplify


NO_LIMIT = -2.0  # a cosine limit that never binds (the file omits the limit)


def solver_constants(geometry, desc):
    g, home = geometry, geometry.home
    t = g.top
    act = home_actuators(g)
    d_home, th1_home = np.array(act[:3]), np.array(act[3:])
    top_home = np.array(home[3:])
    ik = evaluate(desc.kernel("top_ik_terms"), pose=top_home)
    th2_home = -np.arccos(ik["k2"]) - ik["elev"]
    par = evaluate(desc.kernel("top_parasitic"), pose=top_home)["parasitic"]
    modes_b = evaluate(desc.kernel("bottom_mode_terms"), d=d_home, pose=np.array(home[:3]))
    top_c = evaluate(desc.kernel("top_constraints"), theta1=th1_home, theta2=th2_home)
    det_top = top_c["det"]
    rows = np.linalg.norm(top_c["D_theta2"], axis=1)
    rel = abs(det_top[0]) / np.prod(rows) if np.all(rows > 0) else 0.0
    if not rel >= HOME_MARGIN:  # the loader checks the rest of docs/conventions.md's working mode
        raise GeometryError(
            g.source,
            "home",
            f"the top module is singular at home (type II: relative det dD/dtheta_i2 = "
            f"{rel:.3g}, needs >= {HOME_MARGIN:g})",
        )
    psi = np.array([home[4], home[5], par[2]])
    modes_t = evaluate(desc.kernel("top_mode_terms"), theta1=th1_home, theta2=th2_home, psi=psi)
    j_top = evaluate(desc.kernel("top_jacobian"), theta1=th1_home, pose=top_home)["J"]
    h_top = _home_top_hessian(desc.kernel("top_jacobian"), th1_home, top_home, j_top)
    b_mean = float(np.mean([math.hypot(*b) for b in g.bottom.platform_joints]))
    return {
        "poly_degree": desc.info["poly_degree"] if desc.info else None,
        "top_poly_degree": desc.info["top_poly_degree"] if desc.info else None,
        "top_offset": float(top_offset()),
        # Residual scale of D_ij [mm^2]: the squared span of a leg and the platform.
        "top_residual_scale": float(
            max(
                sum(leg) ** 2
                for leg in zip(
                    t.base_radius, t.lower_link, t.upper_link, t.platform_radius, strict=True
                )
            )
        ),
        "rod_sides": list(g.bottom.rod_sides),
        "stroke_min": [s[0] for s in g.bottom.stroke],
        "stroke_max": [s[1] for s in g.bottom.stroke],
        "theta_min": g.top.active_angle[0],
        "theta_max": g.top.active_angle[1],
        # A limit the file leaves out is not enforced: -2 is below every cosine.
        "cos_tilt_limit": NO_LIMIT if t.tilt_limit is None else math.cos(t.tilt_limit),
        "cos_cone_limit": NO_LIMIT if t.s_joint_cone is None else math.cos(t.s_joint_cone),
        # rule 3: per row of bottom_mode_terms' offset (3 joints x slider 1's line, then
        # slider 2's), the sign that is inside the rails
        "rail_inside_sign": [s for s in rail_sides(g.bottom) for _ in range(3)],
        "home_pose": list(home),
        "home_actuators": [float(x) for x in act],
        "home_theta2": [float(x) for x in th2_home],
        "home_det_a_sign": int(np.sign(modes_b["det_a"][0])),
        "home_det_top_sign": int(np.sign(det_top[0])),
        "home_link_c": [float(x) for x in modes_t["link_c"].ravel()],
        "home_top_jacobian": [float(x) for x in j_top.ravel()],
        "home_top_hessian": [float(x) for x in h_top.ravel()],
        "metric_b": b_mean,
        # docs/conventions.md's metric weighs angles by r_c (the legs' mean if they differ)
        "metric_r_c": float(np.mean(t.platform_radius)),
        "l_1": float(np.mean(t.lower_link)),  # a length scale of the knee travel
        # The tracking certificate (docs/top_fk.md): a mode's S joint lies >= 2 l_2,min
        # sin(...) away, a joint change eta moves an S joint by <= 2 l_2,max eta.
        "l_2_min": float(min(t.upper_link)),
        "l_2_max": float(max(t.upper_link)),
        "top_pose_per_rad": top_pose_per_rad(t),
        # The float certificate's float-float residual (plain/top_ff.c): per leg r_b,
        # l_1, l_2, cos/sin o_i, per pair 12, 13, 23 cos(alpha_i - alpha_j), |c_i - c_j|^2.
        **top_leg_constants(t),
        "needle_length": g.needle_length,
        # rad: the encoders' zeros o_i, theta_i1 (reading) = physical angle - o_i
        "active_zero": [float(x) for x in t.active_angle_zero],
        **bottom_certificate_constants(g),
        # The geometry's scale over the default's (its longest rod, 250 mm): length
        # tolerances are written for the default and scaled by this (x1 in mm, x1000 in um).
        "length_unit": geometry_scale(g) / 250.0,
    }


def top_leg_constants(t):
    """The top legs' numbers D_ij = rho_i^2 + rho_j^2 - 2 k_ij rho_i rho_j + (z_i - z_j)^2
    - s_ij is evaluated from (docs/top_fk.md), in double."""
    alpha, beta = np.radians(t.base_angle_deg), np.radians(t.platform_angle_deg)
    radii = zip(t.platform_radius, beta, strict=True)
    c = [r * np.array([math.cos(b), math.sin(b)]) for r, b in radii]
    pairs = ((0, 1), (0, 2), (1, 2))
    return {
        "top_ff_r_b": [float(x) for x in t.base_radius],
        "top_ff_l_1": [float(x) for x in t.lower_link],
        "top_ff_l_2": [float(x) for x in t.upper_link],
        "top_ff_zero_cos": [math.cos(o) for o in t.active_angle_zero],
        "top_ff_zero_sin": [math.sin(o) for o in t.active_angle_zero],
        "top_ff_k": [math.cos(alpha[i] - alpha[j]) for i, j in pairs],
        "top_ff_s": [float(np.dot(c[i] - c[j], c[i] - c[j])) for i, j in pairs],
    }


# The symmetric platform's factor (docs/top_fk.md): S joints moved by <= 2 l_2 eta move
# the 120-degree platform by |dq| <= 2 l_2 eta and r_c |dpsi| <= 6x that for |psi_y| <=
# pi / 3; 32 keeps a factor 2 in hand.
SYMMETRIC_POSE_PER_RAD = 32.0


def top_pose_per_rad(t):
    """The certificate's pose-per-joint-rad factor for this platform: the symmetric one,
    scaled by how much worse this platform's joints pin its pose (the rigid-body
    least-squares map from joint to platform displacements, [dq; r_c dw] per block, in
    the 2-norm, against the 120-degree platform of the same mean radius; never below)."""
    r_c = float(np.mean(t.platform_radius))
    ours = _pin_norms(t.platform_radius, np.radians(t.platform_angle_deg), r_c)
    sym = _pin_norms([r_c] * 3, np.radians([0.0, 120.0, 240.0]), r_c)
    return SYMMETRIC_POSE_PER_RAD * max(1.0, *(o / s for o, s in zip(ours, sym, strict=True)))


def _pin_norms(radii, angles, r_c):
    # dp_i = dq + w x c_i: A maps (dq, r_c w) to the three joints' displacements.
    rows = []
    for r, a in zip(radii, angles, strict=True):
        c = np.array([r * math.cos(a), r * math.sin(a), 0.0]) / r_c
        cross = np.array([[0.0, c[2], -c[1]], [-c[2], 0.0, c[0]], [c[1], -c[0], 0.0]])
        rows.append(np.hstack([np.eye(3), cross]))
    pinv = np.linalg.pinv(np.vstack(rows))
    return np.linalg.norm(pinv[:3], 2), np.linalg.norm(pinv[3:], 2)


def bottom_certificate_constants(g):
    """Constants of the bottom FK's a-posteriori (Kantorovich) test, per geometry.

    F_i = |v_i|^2 - rho_i^2 with v_i = p + R(phi) b_i - s_i, in the variables
    x = (p_x, p_y, B phi) (all mm; B = metric_b, the mean |b_i|). Its Hessian is
    [[2, 0, 2(R'b)_x / B], [0, 2, 2(R'b)_y / B], [., ., 2(|b|^2 - v.R b) / B^2]]; with
    |R'b| = |b| and |v| <= 2 rho inside the small balls the test admits (the step cap),
    the sum of its entries' magnitudes bounds the Lipschitz constant of row i of J in
    the infinity norm: gamma_i = 4 + 8 |b_i| / B + 2 (|b_i|^2 + 2 rho_i |b_i|) / B^2
    [1/mm]. The residual's rounding error is below eps times ``bottom_noise``
    (4 rho (rho + S) from |v|^2 - rho^2 and from v's components, doubled), with S a
    length bounding |p|, |s_i| and |b_i|. ``bottom_radius_cap`` bounds the radius of
    the balls where gamma holds.
    """
    bs = [math.hypot(*b) for b in g.bottom.platform_joints]
    rods = list(g.bottom.rod_lengths)
    big_b = float(np.mean(bs))
    gamma = max(
        4 + 8 * b / big_b + 2 * (b * b + 2 * r * b) / big_b**2
        for b, r in zip(bs, rods, strict=True)
    )
    reach = max(max(abs(x) for x in s) for s in g.bottom.stroke)
    scale = reach + max(math.hypot(*a) for a in g.bottom.slider_reference) + max(rods) + max(bs)
    return {
        "bottom_gamma": float(gamma),
        "bottom_noise": float(2 * max(rods) * (max(rods) + scale)),
        "bottom_step_cap": 0.01 * min(rods),
        # |v_i| <= 2 rho_i holds within r of a solution when (sqrt 2 + |b_i| / B) r <= rho_i
        "bottom_radius_cap": min(r / (2 + b / big_b) for b, r in zip(bs, rods, strict=True)),
    }


def top_offset():
    from .top import OFFSET

    return OFFSET


def _home_top_hessian(jacobian_kernel, theta1, pose, jac, h=1e-5):
    """H[m, k, l] = d^2 pose_m / dtheta1_k dtheta1_l at home, the FK seed's second order.

    Central differences of the Jacobian kernel along the solution's tangent, (theta1,
    pose) +- h (e_l, J e_l): its pose error O(h^2) moves J by O(h^2) too, so the
    difference is good to ~1e-9 relative, far more than a Newton seed needs (and no FK
    solve is needed at generation time). Symmetrized in k, l.
    """
    out = np.zeros((3, 3, 3))
    for col in range(3):
        step = np.zeros(3)
        step[col] = h
        jp = evaluate(jacobian_kernel, theta1=theta1 + step, pose=pose + jac @ step)["J"]
        jm = evaluate(jacobian_kernel, theta1=theta1 - step, pose=pose - jac @ step)["J"]
        out[:, :, col] = (jp - jm) / (2 * h)
    return 0.5 * (out + out.transpose(0, 2, 1))
