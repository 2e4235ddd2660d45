"""The whole robot: T_sc = T_sb T_bc, the needle tip, the twist of the end effector.

docs/conventions.md: the end-effector pose is T_sb(p_x, p_y, phi) T_bc(q, R_bc); the needle's
axis is +z_c and its tip is at (0, 0, needle_length) in {c}.
"""

import sympy as sp

from . import top
from .symbols import needle_length, p_x, p_y, phi, psi_x, psi_y, q_z

POSE = (p_x, p_y, phi, q_z, psi_x, psi_y)


def transform():
    """T_sc as a 4x4 matrix of the six pose coordinates (parasitic terms included)."""
    q, rot_bc, _ = top.full_pose()
    t_sb = sp.eye(4)
    t_sb[:3, :3] = top.rot_z(phi)
    t_sb[0, 3], t_sb[1, 3] = p_x, p_y
    t_bc = sp.eye(4)
    t_bc[:3, :3] = rot_bc
    t_bc[:3, 3] = q
    return t_sb * t_bc


def needle_tip(t_sc=None):
    """Tip of the needle in {s}: T_sc (0, 0, needle_length, 1)."""
    t_sc = transform() if t_sc is None else t_sc
    return (t_sc * sp.Matrix([0, 0, needle_length, 1]))[:3, 0]


def twist_map():
    """M (6x6) with (omega_s, v_tip) = M pose_dot.

    omega_s is the angular velocity of {c} in {s} (the vee of R_dot R^T, summed over the
    pose coordinates), v_tip the velocity of the needle tip in {s}.
    """
    t_sc = transform()
    rot = t_sc[:3, :3]
    tip = needle_tip(t_sc)
    cols = []
    for x in POSE:
        w = rot.diff(x) * rot.T
        omega = sp.Matrix([w[2, 1], w[0, 2], w[1, 0]])
        cols.append(omega.col_join(tip.diff(x)))
    return sp.Matrix.hstack(*cols)
