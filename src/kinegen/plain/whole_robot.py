"""The whole robot: both modules' solvers merged row by row, and the pose maps."""

from functools import partial

import numpy

from kinegen.arrays import ArrayInputError, rows

from .bottom_fk import bottom_fk
from .ik import bottom_ik, top_ik
from .results import OK, finish, finite_out, in_blocks
from .top_fk import top_fk


def merge(rb, rt, value):
    status = numpy.where(rb.status != OK, rb.status, rt.status)
    leg = numpy.where(rb.status != OK, rb.leg, rt.leg + 3 * (rt.leg > 0))
    limit = numpy.where(rb.status != OK, rb.limit, rt.limit)
    return finish(value, status, leg, limit)


def ik_rows(kin, pose, _previous=None):
    rb, rt = bottom_ik(kin, pose[..., :3]), top_ik(kin, pose[..., 3:])
    return merge(rb, rt, numpy.concatenate([rb.value, rt.value], -1))


def ik(kin, pose):
    """Actuators (..., 6) = d_1, d_2, d_3, theta_11, theta_21, theta_31 of poses (..., 6).

    pose = p_x, p_y, phi, q_z, psi_x, psi_y. In a failed row ``leg`` is 1..3 for the
    bottom legs and 4..6 for the top legs 1..3.
    """
    return in_blocks(partial(ik_rows, kin), pose, None, "ik", "pose", kin.BLOCK_ROWS)


def fk_rows(kin, q, previous=None):
    prev_b = prev_t = None
    if previous is not None:
        prev_b, prev_t = previous[..., :3], previous[..., 3:]
    rb, rt = bottom_fk(kin, q[..., :3], prev_b), top_fk(kin, q[..., 3:], prev_t)
    return merge(rb, rt, numpy.concatenate([rb.value, rt.value], -1))


def fk(kin, q, previous=None):
    """Poses (..., 6) of actuators (..., 6): the working mode, or nearest ``previous``."""
    return in_blocks(partial(fk_rows, kin), q, previous, "fk", "q", kin.BLOCK_ROWS)


POSE_ANGLES = (2, 4, 5)  # phi, psi_x, psi_y in a pose (6)
Q_ANGLES = (3, 4, 5)  # theta_11, theta_21, theta_31 in actuators q (6)


def bounded_angles(kin, x, at, name, function, nan_rows):
    """x with its angles (columns ``at``) within POSE_ANGLE_MAX, as the IK and C's
    BAD_INPUT: beyond ~200 rad libm's exact argument reduction is slow on a Cortex-M4F
    (issue 14) and no pose or joint state needs such an angle. A row beyond it raises
    ArrayInputError, or with ``nan_rows`` becomes a NaN row (as a non-finite one)."""
    with numpy.errstate(invalid="ignore"):
        beyond = numpy.isfinite(x).all(-1) & (numpy.abs(x[..., list(at)]) > kin.POSE_ANGLE_MAX).any(
            -1
        )
    if not beyond.any():
        return x
    if not nan_rows:
        row = numpy.argwhere(beyond)[0]
        where = f"row {tuple(int(i) for i in row)}" if x.ndim > 1 else "its value"
        raise ArrayInputError(
            f"{function}: {name}: {where} has an angle beyond POSE_ANGLE_MAX = "
            f"{kin.POSE_ANGLE_MAX:g} rad (BAD_INPUT in the C backend)"
        )
    x = x.copy()
    x[beyond] = numpy.nan
    return x


def parasitic(kin, pose, nan_rows=False):
    """(q_x, q_y, psi_z) (..., 3) of poses (..., 6) (or top poses (..., 3)).

    No status: a NaN or Inf input, or an angle beyond POSE_ANGLE_MAX (64 rad; C's
    BAD_INPUT), raises ArrayInputError (an overflow ArithmeticError); ``nan_rows=True``
    lets such rows (failed rows of a batch) through as NaN rows.
    """
    try:
        n = 3 if numpy.shape(pose)[-1:] == (3,) else 6
    except ValueError:  # ragged: let _rows say so
        n = 6
    pose = rows(pose, "pose", n, "parasitic", finite=not nan_rows)
    at = POSE_ANGLES if n == 6 else (1, 2)
    pose = bounded_angles(kin, pose, at, "pose", "parasitic", nan_rows)
    return finite_out(kin.top_parasitic(pose[..., -3:]).parasitic, "parasitic", pose)


def transform(kin, pose, nan_rows=False):
    """T_sc (..., 4, 4) of poses (..., 6). Bad input (NaN, Inf, huge angles): as ``parasitic``."""
    pose = rows(pose, "pose", 6, "transform", finite=not nan_rows)
    pose = bounded_angles(kin, pose, POSE_ANGLES, "pose", "transform", nan_rows)
    return finite_out(kin.robot_transform(pose).T_sc, "transform", pose)


def needle_tip(kin, pose, nan_rows=False):
    """Needle tip (..., 3) in {s} of poses (..., 6). Bad input: as ``parasitic``."""
    pose = rows(pose, "pose", 6, "needle_tip", finite=not nan_rows)
    pose = bounded_angles(kin, pose, POSE_ANGLES, "pose", "needle_tip", nan_rows)
    return finite_out(kin.robot_transform(pose).tip, "needle_tip", pose)


def jacobian(kin, q, pose, nan_rows=False):
    """Velocity Jacobians at actuators q (..., 6) and the matching pose (..., 6).

    Returns (J_pose, J_twist, dets): pose_dot = J_pose q_dot (block diagonal),
    (omega_s, v_tip) = J_twist q_dot, and dets (..., 4) = det of the bottom type II,
    bottom type I, top type II and top type I constraint Jacobians (zero: singular).
    NaN or Inf input, or an angle (phi, psi_x, psi_y, theta_i1) beyond POSE_ANGLE_MAX,
    raises ArrayInputError; ``nan_rows=True`` gives NaN rows instead.
    """
    q = rows(q, "q", 6, "jacobian", finite=not nan_rows)
    pose = rows(pose, "pose", 6, "jacobian", finite=not nan_rows)
    q = bounded_angles(kin, q, Q_ANGLES, "q", "jacobian", nan_rows)
    pose = bounded_angles(kin, pose, POSE_ANGLES, "pose", "jacobian", nan_rows)
    # Finite but huge inputs (1e308) overflow: the determinants' test below says so.
    with numpy.errstate(over="ignore", invalid="ignore", divide="ignore"):
        jb, db_x, db_d = kin.bottom_jacobian(q[..., :3], pose[..., :3])
        jt, dt_x, dt_t = kin.top_jacobian(q[..., 3:], pose[..., 3:])
        batch = jb.shape[:-2]
        j_pose = numpy.zeros(batch + (6, 6))
        j_pose[..., :3, :3], j_pose[..., 3:, 3:] = jb, jt
        j_twist = kin.robot_twist_map(pose).M @ j_pose
    dets = numpy.concatenate([db_x, db_d, dt_x, dt_t], -1)
    if not nan_rows and not numpy.isfinite(dets).all():  # as C's BAD_INPUT
        raise ArithmeticError("jacobian: the determinants overflow (inputs too large)")
    if nan_rows:  # no test on J: it is unbounded at a singularity (dets say so)
        bad = ~(numpy.isfinite(q).all(-1) & numpy.isfinite(pose).all(-1))
        for out in (j_pose, j_twist, dets):
            out[bad] = numpy.nan
    return j_pose, j_twist, dets
