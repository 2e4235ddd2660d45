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

    omega_s is the angular velocity of {c} in {s}: R_sc = R_z(phi) R_x(psi_x) R_y(psi_y)
    R_z(psi_z) turns about each factor's axis carried into {s} by the factors before it,
    at that angle's rate (psi_z's through the parasitic motion). Written so rather than
    as the vee of R_dot R^T: that product of full rotations swells past use once the
    legs differ (minutes of SymPy), where this is four axes. v_tip is the velocity of
    the needle tip in {s}.
    """
    tip = needle_tip(transform())
    pz = top.parasitic_motion()[2]
    r_phi = top.rot_z(phi)
    r_x = r_phi * top.rot_x(psi_x)
    r_y = r_x * top.rot_y(psi_y)
    axes = [(phi, top.Z), (psi_x, r_phi[:, 0]), (psi_y, r_x[:, 1]), (pz, r_y[:, 2])]
    cols = []
    for x in POSE:
        omega = sp.zeros(3, 1)
        for angle, axis in axes:
            omega += axis * sp.diff(angle, x)
        cols.append(omega.col_join(tip.diff(x)))
    return sp.Matrix.hstack(*cols)
