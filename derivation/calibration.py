"""The calibration model: loop closures and tool of a robot whose every leg differs.

The symmetric derivation (bottom.py, top.py) is written with one rail direction, one
top radius and one link length for all legs. Calibration needs the derivative of the
tool with respect to each leg's own geometry, so this module writes the same loop
closures (docs/conventions.md, generalised per leg as issue 10 asks) with per-leg
symbols: rail angles gamma_i (u_i = (cos gamma_i, sin gamma_i)), slider zero offsets
z_i, base radii r_b,i, base angles alpha_i, platform radii r_c,i and angles beta_i,
links l_1,i, l_2,i and active joint zero offsets o_i (theta_i1 = encoder reading +
o_i). The geometry file ties some of them together today (one base radius, ...): the
parameter table in ``kinegen.calibration`` says which symbols each file key moves.

The unknowns x are the bottom pose (p_x, p_y, phi), the top pose (q_x, q_y, q_z,
psi_x, psi_y, psi_z, the parasitic terms included) and the passive angles theta_i2: 12
unknowns for 12 equations F(x, actuators, parameters) = 0 (3 rod lengths, 3 x 3
leg-point closures). The tool is the needle tip and axis in {s}. The identification
Jacobian follows by implicit differentiation, d tool/dp = T_x dx/dp + T_p with
dx/dp = -(F_x)^-1 F_p: the symbolic F_x, F_p, T_x, T_p are returned here and the 12 x 12
solve is done numerically per pose (a symbolic 12 x 12 inverse would be enormous and
no more accurate).
"""

from dataclasses import dataclass

import sympy as sp

from . import robot, top
from .symbols import (
    a,
    b,
    d,
    l_1,
    l_2,
    needle_length,
    p_x,
    p_y,
    phi,
    psi_x,
    psi_y,
    psi_z,
    q_x,
    q_y,
    q_z,
    r_b,
    r_c,
    rho,
    rot2,
    theta1,
    theta2,
)

# Per-leg parameter symbols. The bottom's a_i, b_i, rho_i and the top's r_b,i, r_c,i,
# l_1,i, l_2,i are the derivation's own (symbols.py). The angles are new symbols here, in
# radians: symbols.py carries alpha_i, beta_i, o_i in degrees (exact decimals for the
# generated code), and the rails as (u_x, u_y) pairs where calibration needs one angle.
gamma = list(sp.symbols("gamma_1 gamma_2 gamma_3", real=True))
slider_zero = list(sp.symbols("z_1 z_2 z_3", real=True))
alpha = list(sp.symbols("alpha_1 alpha_2 alpha_3", real=True))
beta = list(sp.symbols("beta_1 beta_2 beta_3", real=True))
theta_zero = list(sp.symbols("o_1 o_2 o_3", real=True))

UNKNOWNS = [p_x, p_y, phi, q_x, q_y, q_z, psi_x, psi_y, psi_z, *theta2]
ACTUATORS = [*d, *theta1]
PARAMETERS = [
    *gamma,
    *[c for ai in a for c in ai],
    *[c for bi in b for c in bi],
    *rho,
    *slider_zero,
    *r_b,
    *alpha,
    *r_c,
    *beta,
    *l_1,
    *l_2,
    needle_length,
    *theta_zero,
]


def rail(i):
    """u_i, the unit direction of slider i's rail."""
    return sp.Matrix([sp.cos(gamma[i]), sp.sin(gamma[i])])


def bottom_closures():
    """||p + R(phi) b_i - a_i - (d_i + z_i) u_i||^2 - rho_i^2 (per leg)."""
    out = []
    for i in range(3):
        c = sp.Matrix([p_x, p_y]) + rot2(phi) * b[i] - a[i] - (d[i] + slider_zero[i]) * rail(i)
        out.append(c.dot(c) - rho[i] ** 2)
    return out


def _in_plane(i, length, angle):
    """length (cos(angle) e_i - sin(angle) z_b) with e_i at base angle alpha_i (Eq. 24)."""
    e = sp.Matrix([sp.cos(alpha[i]), sp.sin(alpha[i]), 0])
    return length * (sp.cos(angle) * e - sp.sin(angle) * top.Z)


def top_closures():
    """O_i3 from the leg minus O_i3 from the platform, 3 components per leg."""
    rot = top.rotation(psi_x, psi_y, psi_z)
    q = sp.Matrix([q_x, q_y, q_z])
    out = []
    for i in range(3):
        base = _in_plane(i, r_b[i], 0)
        leg = (
            base + _in_plane(i, l_1[i], theta1[i] + theta_zero[i]) + _in_plane(i, l_2[i], theta2[i])
        )
        s_joint = q + rot * sp.Matrix([r_c[i] * sp.cos(beta[i]), r_c[i] * sp.sin(beta[i]), 0])
        out.extend(leg - s_joint)
    return out


def tool():
    """Needle tip (3) and axis (3) in {s}: T_sb T_bc applied to (0, 0, n) and z_c."""
    t_sb = sp.eye(4)
    t_sb[:3, :3] = top.rot_z(phi)
    t_sb[0, 3], t_sb[1, 3] = p_x, p_y
    t_bc = sp.eye(4)
    t_bc[:3, :3] = top.rotation(psi_x, psi_y, psi_z)
    t_bc[:3, 3] = sp.Matrix([q_x, q_y, q_z])
    t_sc = t_sb * t_bc
    return list(robot.needle_tip(t_sc)) + list(t_sc[:3, 2])


@dataclass
class CalibrationModel:
    """Symbolic pieces of the calibration model (lists / matrices of expressions)."""

    unknowns: list
    actuators: list
    parameters: list
    closures: sp.Matrix  # F (12)
    closures_x: sp.Matrix  # dF/dx (12 x 12)
    closures_p: sp.Matrix  # dF/dp (12 x n_p)
    tool: sp.Matrix  # tip, axis (6)
    tool_x: sp.Matrix  # (6 x 12)
    tool_p: sp.Matrix  # (6 x n_p): only the needle length enters directly


def model():
    """The closures F, the tool and their partial derivatives (implicit differentiation)."""
    F = sp.Matrix(bottom_closures() + top_closures())
    T = sp.Matrix(tool())
    X, P = sp.Matrix(UNKNOWNS), sp.Matrix(PARAMETERS)
    return CalibrationModel(
        unknowns=list(UNKNOWNS),
        actuators=list(ACTUATORS),
        parameters=list(PARAMETERS),
        closures=F,
        closures_x=F.jacobian(X),
        closures_p=F.jacobian(P),
        tool=T,
        tool_x=T.jacobian(X),
        tool_p=T.jacobian(P),
    )
