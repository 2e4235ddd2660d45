"""Numbers the solvers need besides the kernels: limits, and the working mode at home.

docs/conventions.md defines the working mode as the mode of the home pose, so the signs the
solvers must keep (det A, det dD/dtheta_i2) and the S joints' home directions are
evaluated here, once, from the lowered kernels at the home pose.
"""

import math

import numpy as np
import sympy as sp

from kinegen.geometry import HOME_MARGIN, GeometryError, geometry_scale, home_actuators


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


def solver_constants(geometry, desc):
    g, home = geometry, geometry.home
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
    n = np.array([g.bottom.rail_direction[1], -g.bottom.rail_direction[0]])
    rails = [float(np.dot(n, a)) for a in g.bottom.slider_reference]
    b_mean = float(np.mean([math.hypot(*b) for b in g.bottom.platform_joints]))
    return {
        "poly_degree": desc.info["poly_degree"] if desc.info else None,
        "top_poly_degree": desc.info["top_poly_degree"] if desc.info else None,
        "top_offset": float(top_offset()),
        # Residual scale of D_ij [mm^2]: the squared span of a leg and the platform.
        "top_residual_scale": float(
            (g.top.base_radius + g.top.lower_link + g.top.upper_link + g.top.platform_radius) ** 2
        ),
        "rod_sides": list(g.bottom.rod_sides),
        "stroke_min": [s[0] for s in g.bottom.stroke],
        "stroke_max": [s[1] for s in g.bottom.stroke],
        "theta_min": g.top.active_angle[0],
        "theta_max": g.top.active_angle[1],
        "cos_tilt_limit": math.cos(g.top.tilt_limit),
        "cos_cone_limit": math.cos(g.top.s_joint_cone),
        "rail_offset_min": min(rails),
        "rail_offset_max": max(rails),
        "home_pose": list(home),
        "home_actuators": [float(x) for x in act],
        "home_theta2": [float(x) for x in th2_home],
        "home_det_a_sign": int(np.sign(modes_b["det_a"][0])),
        "home_det_top_sign": int(np.sign(det_top[0])),
        "home_link_c": [float(x) for x in modes_t["link_c"].ravel()],
        "home_top_jacobian": [float(x) for x in j_top.ravel()],
        "home_top_hessian": [float(x) for x in h_top.ravel()],
        "metric_b": b_mean,
        "metric_r_c": g.top.platform_radius,
        "r_b": g.top.base_radius,
        "l_1": g.top.lower_link,
        "l_2": g.top.upper_link,
        "needle_length": g.needle_length,
        **bottom_certificate_constants(g),
        # The geometry's scale over the default's (its longest rod, 250 mm): length
        # tolerances are written for the default and scaled by this (x1 in mm, x1000 in um).
        "length_unit": geometry_scale(g) / 250.0,
    }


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
