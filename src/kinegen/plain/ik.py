"""Inverse kinematics of both modules (closed form) and the checks of their answers.

The derived kernels give the solution and every limit and mode term of it; what is
here is the order of the checks (the first failing cause is reported).

Solvers take the generated module first (``kin``; see kinegen.plain).
"""

import numpy

from kinegen.arrays import rows

from .bottom_fk import bottom_working_mode
from .results import (
    BAD_INPUT,
    JOINT_LIMIT,
    LIMIT_ACTIVE_ANGLE,
    LIMIT_LEG_REACH,
    LIMIT_RAIL_REACH,
    LIMIT_STROKE,
    OK,
    UNREACHABLE,
    WRONG_MODE,
    Result,
    finish,
    flag,
    flag_legs,
    new_status,
)
from .top_terms import flag_top_limits


def bottom_ik(kin, pose):
    """Slider displacements d (..., 3) of bottom poses (p_x, p_y, phi) (..., 3)."""
    pose = rows(pose, "pose", 3, "bottom_ik")
    status, leg, limit = new_status(pose.shape[:-1])
    bad = ~numpy.isfinite(pose).all(-1) | ~(numpy.abs(pose[..., 2]) <= kin.POSE_ANGLE_MAX)
    flag(status, leg, limit, bad, BAD_INPUT)
    safe = numpy.where(numpy.isfinite(pose), pose, 0.0)
    # A finite pose far out (1e308 mm) overflows the terms to inf: disc < 0 then says
    # UNREACHABLE, as IEEE arithmetic does in the C backend.
    with numpy.errstate(over="ignore", invalid="ignore"):
        proj, disc = kin.bottom_ik_terms(safe)
    flag_legs(status, leg, limit, disc < 0.0, UNREACHABLE, LIMIT_RAIL_REACH)
    d = proj - kin.ROD_SIDES * numpy.sqrt(numpy.maximum(disc, 0.0))
    out = (d < kin.STROKE_MIN) | (d > kin.STROKE_MAX)
    flag_legs(status, leg, limit, out, JOINT_LIMIT, LIMIT_STROKE)
    # Rule 1 holds by the choice of root; rules 2 and 3 decide whether the pose lies in
    # the working mode's region at all (beyond det A = 0 it belongs to another mode).
    usable = (status == OK)[..., None]  # failed rows: zeros, no overflow in the mode test
    mode = bottom_working_mode(kin, numpy.where(usable, d, 0.0), numpy.where(usable, safe, 0.0))
    flag(status, leg, limit, ~mode, WRONG_MODE)
    return finish(d, status, leg, limit)


def top_ik_full(kin, pose):
    """Active and passive angles (..., 6) = theta_i1, theta_i2 of top poses (q_z, psi_x, psi_y)."""
    pose = rows(pose, "pose", 3, "top_ik_full")
    status, leg, limit = new_status(pose.shape[:-1])
    angles = numpy.abs(pose[..., 1:]) <= kin.POSE_ANGLE_MAX
    bad = ~numpy.isfinite(pose).all(-1) | ~angles.all(-1)
    flag(status, leg, limit, bad, BAD_INPUT)
    safe = numpy.where(numpy.isfinite(pose), pose, kin.HOME_POSE[3:])
    # One kernel for the closed form and every limit and mode term of its solution (as
    # the C backend); rows with |k| > 1 get NaN there and are flagged first, a finite
    # pose far out (q_z = 1e308 mm) overflows and is BAD_INPUT below, as in C.
    with numpy.errstate(invalid="ignore", over="ignore", divide="ignore"):
        k1, k2, theta, _, s_above, cos_tilt, link_c, det = kin.top_ik_solution(safe)
    reach = (numpy.abs(k1) > 1.0) | (numpy.abs(k2) > 1.0)
    flag_legs(status, leg, limit, reach, UNREACHABLE, LIMIT_LEG_REACH)
    theta1 = theta[..., :3]
    out = (theta1 < kin.THETA_MIN) | (theta1 > kin.THETA_MAX)
    flag_legs(status, leg, limit, out, JOINT_LIMIT, LIMIT_ACTIVE_ANGLE)
    flag_top_limits(kin, status, leg, limit, cos_tilt, link_c)
    flag(status, leg, limit, safe[..., 0] <= 0.0, UNREACHABLE)
    flag_legs(status, leg, limit, s_above <= 0.0, UNREACHABLE, LIMIT_LEG_REACH)
    # docs/conventions.md rule 4: beyond det(dD/dtheta_i2) = 0 the pose belongs to another mode.
    flag(status, leg, limit, det[..., 0] * kin.HOME_DET_TOP_SIGN <= 0.0, WRONG_MODE)
    flag(status, leg, limit, ~numpy.isfinite(theta).all(-1), BAD_INPUT)  # overflow
    return finish(theta, status, leg, limit)


def top_ik(kin, pose):
    """Active angles theta_i1 (..., 3) of top poses (q_z, psi_x, psi_y) (..., 3)."""
    r = top_ik_full(kin, rows(pose, "pose", 3, "top_ik"))
    return Result(r.value[..., :3], r.status, r.leg, r.limit)
