"""The top module's pose and mode terms of solved joints, its limits and its metric.

Solvers take the generated module first (``kin``; see kinegen.plain).
"""

import math

import numpy

from .results import JOINT_LIMIT, LIMIT_CONE, LIMIT_TILT, flag, flag_legs, previous_ok, wrap


def top_pose6_principal(kin, pose):
    """(q_x, q_y, q_z, psi_x, psi_y, psi_z) of top poses with psi_z on the principal
    branch |psi_z| <= pi/2 of Eq. 15 (docs/conventions.md rule 3), whatever the sign of
    the branch's denominator: the form top_fk_all returns every mode in.

    psi_z solves A cos psi_z + B sin psi_z = 0 (derivation/top.py parasitic_motion, per
    leg); top_parasitic gives the root atan2(-A, B), and the other root, psi_z -+ pi,
    is the principal one where that lies beyond pi/2. Only the symmetric design reduces
    this to tan psi_z = -s_x s_y / (c_x + c_y): with per-leg angles or radii that
    shortcut puts the S joints up to 0.5 mm off their leg planes, enough for the
    nearest-previous metric to choose another mode (tests/test_previous_pose6.py)."""
    with numpy.errstate(divide="ignore", invalid="ignore"):
        par = kin.top_parasitic(pose).parasitic
    # A = B = 0 (e.g. psi_x = 0, psi_y = pi): every psi_z closes the planes; pi / 2 then.
    degenerate = ~numpy.isfinite(par).all(-1)
    psi_z = numpy.where(degenerate, math.pi / 2, par[..., 2])
    fold = numpy.abs(psi_z) > math.pi / 2
    psi_z = numpy.where(fold, psi_z - numpy.copysign(math.pi, psi_z), psi_z)
    again = (fold | degenerate)[..., None]
    q = numpy.where(again, kin.top_parasitic_q(pose, psi_z[..., None]).q, par[..., :2])
    return numpy.stack([q[..., 0], q[..., 1], pose[..., 0], pose[..., 1], pose[..., 2], psi_z], -1)


def flag_top_limits(kin, status, leg, limit, cos_tilt, link_c):
    """The tilt limit and the S-joint cones, from the kernels' cos_tilt and link_c."""
    flag(status, leg, limit, cos_tilt[..., 0] < kin.COS_TILT_LIMIT, JOINT_LIMIT, 0, LIMIT_TILT)
    cos_cone = (link_c * kin.HOME_LINK_C).sum(-1)
    flag_legs(status, leg, limit, cos_cone < kin.COS_CONE_LIMIT, JOINT_LIMIT, LIMIT_CONE)


def top_terms(kin, theta1, theta2):
    """(pose6, in the working mode, cos_tilt, link_c) of solved joints.

    One fused kernel of the joints' cos/sin (top_fk_terms: the pose from the joint
    triangle, docs/conventions.md's rule 1-3 terms, the limit terms) and rule 4's det; the same test
    as top_working_mode, at a third of its kernel evaluations.
    """
    trig = (numpy.cos(theta1), numpy.sin(theta1), numpy.cos(theta2), numpy.sin(theta2))
    pose6, knee, s_above, cos_tilt, link_c, cos_sum = kin.top_fk_terms(*trig)
    det = kin.top_constraints_trig(*trig).det[..., 0]
    mode = (knee > 0.0).all(-1) & (s_above > 0.0).all(-1) & (pose6[..., 2] > 0.0)
    mode &= (numpy.abs(pose6[..., 5]) < math.pi / 2) & (cos_sum[..., 0] > 0.0)
    return pose6, mode & (det * kin.HOME_DET_TOP_SIGN > 0.0), cos_tilt, link_c


def top_working_mode(kin, theta1, theta2, pose6):
    """(...) bool: docs/conventions.md's top rules 1-4 for solved joint angles."""
    psi = pose6[..., 3:]
    knee, s_above, _, _ = kin.top_mode_terms(theta1, theta2, psi)
    det = kin.top_constraints(theta1, theta2).det[..., 0]
    mode = (knee > 0.0).all(-1) & (s_above > 0.0).all(-1) & (pose6[..., 2] > 0.0)
    mode &= numpy.abs(psi[..., 2]) < math.pi / 2
    mode &= numpy.cos(psi[..., 0]) + numpy.cos(psi[..., 1]) > 0.0
    return mode & (det * kin.HOME_DET_TOP_SIGN > 0.0)


def top_previous_ok(kin, previous):
    """(...,) bool: a previous top pose (q_z, psi_x, psi_y) that is finite and bounded."""
    return previous_ok(
        previous, kin.PREVIOUS_LENGTH_MAX, kin.PREVIOUS_ANGLE_MAX, kin.PREVIOUS_ANGLE_MAX
    )


def top_distance(kin, a6, b6):
    """docs/conventions.md's top metric |dq|^2 + (r_c dpsi)^2.

    Over six-value top poses (q_x, q_y, q_z, psi_x, psi_y, psi_z), angles wrapped.
    """
    dq = a6[..., :3] - b6[..., :3]
    dpsi = wrap(a6[..., 3:] - b6[..., 3:])
    return (dq**2).sum(-1) + (kin.METRIC_R_C**2) * (dpsi**2).sum(-1)
