"""The CasADi backend's composed expressions and Functions, over the derived kernels.

The closed-form IK of each module, the FK as an unrolled Newton iteration from a seed,
the limit terms and the velocity Jacobians, and the casadi.Function objects with named
ports. Each takes the generated CasADi module (``kin``: its kernels, as CasADi
expressions, and constants) as its first argument; that module binds it (plain.bind).
"""

import casadi
import numpy


def bottom_ik_expr(kin, pose):
    """Slider displacements d of the working mode (rule 1's rod sides) and disc >= 0."""
    proj, disc = kin.bottom_ik_terms(pose)
    sides = casadi.DM(kin.ROD_SIDES)
    return proj - sides * casadi.sqrt(disc), disc


def top_ik_expr(kin, pose):
    """Active angles (encoder readings: physical - o_i) and passive angles of a top pose
    (Eq. 20, closed form) and k1, k2."""
    k1, k2, elev, _, _ = kin.top_ik_terms(pose)
    return casadi.acos(k1) - elev - casadi.DM(kin.ACTIVE_ZERO), -casadi.acos(k2) - elev, k1, k2


def ik_expr(kin, pose6):
    d, _ = bottom_ik_expr(kin, pose6[0:3])
    theta1, _, _, _ = top_ik_expr(kin, pose6[3:6])
    return casadi.vertcat(d, theta1)


def bottom_fk_expr(kin, d, seed):
    """Newton on the loop closures F(d, pose) = 0 from the seed pose."""
    pose = seed
    for _ in range(kin.BOTTOM_NEWTON_STEPS):
        F, F_pose = kin.bottom_residual(d, pose)
        pose = pose - casadi.solve(F_pose, F)
    return pose, kin.bottom_residual(d, pose).F


def top_fk_expr(kin, theta1, theta2_seed):
    """Newton on Eq. 25 (D(theta1, theta2) = 0) from the seed passive angles.

    Local: the mode Newton reaches from the seed (not the global root set of NumPy's
    top_fk_all); the seed must lie near the wanted mode, as a previous state does.
    """
    theta2 = theta2_seed
    for _ in range(kin.TOP_NEWTON_STEPS):
        D, D_theta2, _ = kin.top_constraints(theta1, theta2)
        theta2 = theta2 - casadi.solve(D_theta2, D)
    pose6 = kin.top_pose_from_joints(theta1, theta2).pose6
    return pose6, theta2, kin.top_constraints(theta1, theta2).D


def fk_expr(kin, q, seed):
    """Pose of actuators q by Newton from the seed pose (both modules)."""
    bottom, F = bottom_fk_expr(kin, q[0:3], seed[0:3])
    theta2_seed = top_ik_expr(kin, seed[3:6])[1]
    top6, _, D = top_fk_expr(kin, q[3:6], theta2_seed)
    return casadi.vertcat(bottom, top6[2:5]), casadi.vertcat(F, D)


def limit_terms_expr(kin, pose6):
    """Everything a limit or the working mode constrains, as functions of the pose."""
    d, disc = bottom_ik_expr(kin, pose6[0:3])
    theta1, theta2, k1, k2 = top_ik_expr(kin, pose6[3:6])
    psi = casadi.vertcat(pose6[4:6], kin.top_parasitic(pose6[3:6]).parasitic[2])
    knee, s_above, cos_tilt, link_c = kin.top_mode_terms(theta1, theta2, psi)
    home_link = casadi.DM(kin.HOME_LINK_C).reshape((3, 3)).T
    cos_cone = casadi.sum2(link_c * home_link)
    side, det_a, offset = kin.bottom_mode_terms(d, pose6[0:3])
    _, det_bx, det_bd = kin.bottom_jacobian(d, pose6[0:3])
    _, det_tx, det_tt = kin.top_jacobian(theta1, pose6[3:6])
    dets = casadi.vertcat(det_bx, det_bd, det_tx, det_tt)
    return {
        "d": d,
        "theta1": theta1,
        "disc": disc,
        "k1": k1,
        "k2": k2,
        "cos_tilt": cos_tilt,
        "cos_cone": cos_cone,
        "knee": knee,
        "s_above": s_above,
        "side": side,
        "det_a": det_a,
        "rail_inside": offset * casadi.DM(kin.RAIL_INSIDE_SIGN),  # > 0: rule 3
        "dets": dets,
    }


def jacobian_expr(kin, q, pose6):
    """(J_pose, J_twist, dets) as the NumPy module's ``jacobian``."""
    jb, db_x, db_d = kin.bottom_jacobian(q[0:3], pose6[0:3])
    jt, dt_x, dt_t = kin.top_jacobian(q[3:6], pose6[3:6])
    zero = casadi.SX.zeros(3, 3) if isinstance(q, casadi.SX) else casadi.MX.zeros(3, 3)
    j_pose = casadi.vertcat(casadi.horzcat(jb, zero), casadi.horzcat(zero, jt))
    j_twist = casadi.mtimes(kin.robot_twist_map(pose6).M, j_pose)
    return j_pose, j_twist, casadi.vertcat(db_x, db_d, dt_x, dt_t)


def sym(name, n):
    return casadi.SX.sym(name, n)


def named_function(name, inputs, outputs):
    """A Function from {name: SX} dicts, keeping the order and the names."""
    return casadi.Function(
        name, list(inputs.values()), list(outputs.values()), list(inputs), list(outputs)
    )


def functions(kin):
    """The robot's Functions (plus every kernel's), by name.

    ik(pose[6]) -> q[6]; bottom_ik(pose[3]) -> d[3], disc[3];
    top_ik(pose[3]) -> theta1[3], theta2[3]; fk(q[6], seed[6]) -> pose[6], residual[6];
    bottom_fk(d[3], seed[3]) -> pose[3], residual[3];
    top_fk(theta1[3], theta2_seed[3]) -> pose[3], pose6[6], theta2[3], residual[3];
    constraints(q[6], x[6]) -> residual[6], residual_x[6x6], residual_q[6x6] with
    x = (p_x, p_y, phi, theta_12, theta_22, theta_32) (CasADi's own derivatives);
    parasitic(pose[6]) -> parasitic[3] (q_x, q_y, psi_z);
    needle_tip(pose[6]) -> tip[3], axis[3]; transform(pose[6]) -> T_sc[4x4];
    jacobian(q[6], pose[6]) -> J_pose[6x6], J_twist[6x6], dets[4];
    limit_terms(pose[6]) -> see ``limit_terms_expr``.
    """
    f = kin.kernel_functions()
    pose6, pose3, q6 = sym("pose", 6), sym("pose", 3), sym("q", 6)
    q3, seed3 = sym("d", 3), sym("seed", 3)
    f["ik"] = named_function("ik", {"pose": pose6}, {"q": ik_expr(kin, pose6)})
    d, disc = bottom_ik_expr(kin, pose3)
    f["bottom_ik"] = named_function("bottom_ik", {"pose": pose3}, {"d": d, "disc": disc})
    theta1, theta2, _, _ = top_ik_expr(kin, pose3)
    f["top_ik"] = named_function("top_ik", {"pose": pose3}, {"theta1": theta1, "theta2": theta2})
    seed6 = sym("seed", 6)
    pose, residual = fk_expr(kin, q6, seed6)
    f["fk"] = named_function("fk", {"q": q6, "seed": seed6}, {"pose": pose, "residual": residual})
    pose, residual = bottom_fk_expr(kin, q3, seed3)
    f["bottom_fk"] = named_function(
        "bottom_fk", {"d": q3, "seed": seed3}, {"pose": pose, "residual": residual}
    )
    theta1 = sym("theta1", 3)
    top6, theta2, residual = top_fk_expr(kin, theta1, seed3)
    f["top_fk"] = named_function(
        "top_fk",
        {"theta1": theta1, "theta2_seed": seed3},
        {"pose": top6[2:5], "pose6": top6, "theta2": theta2, "residual": residual},
    )
    x6 = sym("x", 6)
    res = casadi.vertcat(
        kin.bottom_residual(q6[0:3], x6[0:3]).F, kin.top_constraints(q6[3:6], x6[3:6]).D
    )
    f["constraints"] = named_function(
        "constraints",
        {"q": q6, "x": x6},
        {
            "residual": res,
            "residual_x": casadi.jacobian(res, x6),
            "residual_q": casadi.jacobian(res, q6),
        },
    )
    f["parasitic"] = named_function(
        "parasitic", {"pose": pose6}, {"parasitic": kin.top_parasitic(pose6[3:6]).parasitic}
    )
    t_sc, tip = kin.robot_transform(pose6)
    f["needle_tip"] = named_function(
        "needle_tip", {"pose": pose6}, {"tip": tip, "axis": t_sc[0:3, 2]}
    )
    f["transform"] = named_function("transform", {"pose": pose6}, {"T_sc": t_sc})
    j_pose, j_twist, dets = jacobian_expr(kin, q6, pose6)
    f["jacobian"] = named_function(
        "jacobian", {"q": q6, "pose": pose6}, {"J_pose": j_pose, "J_twist": j_twist, "dets": dets}
    )
    f["limit_terms"] = named_function("limit_terms", {"pose": pose6}, limit_terms_expr(kin, pose6))
    return f


def batch(function, *arrays):
    """Evaluate ``function`` on rows: inputs (n, size) arrays, outputs (n, rows[, cols]).

    Uses ``Function.map`` (one call for all rows): a test and benchmark helper.
    """
    arrays = [numpy.atleast_2d(numpy.asarray(a, dtype=float)) for a in arrays]
    n = max(a.shape[0] for a in arrays)
    args = [numpy.broadcast_to(a, (n, a.shape[1])).T for a in arrays]
    outs = function.map(n)(*args)
    outs = outs if isinstance(outs, tuple) else (outs,)
    result = []
    for i, out in enumerate(outs):
        rows, cols = function.size_out(i)
        # map concatenates the outputs horizontally: column c of row k is c + cols k
        arr = numpy.asarray(out).reshape(rows, cols, n, order="F").transpose(2, 0, 1)
        result.append(arr[..., 0] if cols == 1 else arr)
    return tuple(result)
