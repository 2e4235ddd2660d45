"""The symbols of the derivation: geometry parameters and the kinematic variables.

Geometry symbols carry the names of ``Geometry.numeric_values()`` so that a geometry's
numbers substitute by name. Variables are the inputs of the generated functions.
"""

import sympy as sp

# Bottom 3-PRR geometry (docs/conventions.md): rail directions u_i (one per slider; the
# symmetric design's are equal), slider references a_i, platform joints b_i (in {b}),
# rod lengths rho_i = ||c_i||.
u = [sp.Matrix(sp.symbols(f"u{i}_x u{i}_y", real=True)) for i in (1, 2, 3)]
a = [sp.Matrix(sp.symbols(f"a{i}_x a{i}_y", real=True)) for i in (1, 2, 3)]
b = [sp.Matrix(sp.symbols(f"b{i}_x b{i}_y", real=True)) for i in (1, 2, 3)]
rho = list(sp.symbols("rho_1 rho_2 rho_3", positive=True))

# Top 3-RRS geometry, per leg i (docs/geometry.md): base radius r_b,i at base angle
# alpha_i, platform radius r_c,i at platform angle beta_i (in {c}), lower/upper links
# l_1,i, l_2,i, and the active joint's encoder zero o_i (theta_i1 = reading + o_i).
# Angles are symbols in degrees, substituted as exact decimals: 120 deg stays 2 pi / 3,
# so the symmetric design's cancellations stay exact.
r_b = list(sp.symbols("r_b1 r_b2 r_b3", positive=True))
r_c = list(sp.symbols("r_c1 r_c2 r_c3", positive=True))
l_1 = list(sp.symbols("l_11 l_12 l_13", positive=True))
l_2 = list(sp.symbols("l_21 l_22 l_23", positive=True))
alpha_deg = list(sp.symbols("alpha_deg_1 alpha_deg_2 alpha_deg_3", real=True))
beta_deg = list(sp.symbols("beta_deg_1 beta_deg_2 beta_deg_3", real=True))
o_deg = list(sp.symbols("o_deg_1 o_deg_2 o_deg_3", real=True))
alpha = [sp.pi * x / 180 for x in alpha_deg]  # radians
beta = [sp.pi * x / 180 for x in beta_deg]
theta_zero = [sp.pi * x / 180 for x in o_deg]
# +-1: orients derivation/top.py's leg-plane weights w (kinegen.geometry picks it so the
# psi_z term sum w_i r_c,i cos(alpha_i - beta_i) is positive: psi_z's principal branch).
plane_sign = sp.Symbol("plane_sign", real=True)
needle_length = sp.Symbol("needle_length", positive=True)

# Bottom variables: slider displacements and the platform pose.
d = list(sp.symbols("d_1 d_2 d_3", real=True))
p_x, p_y, phi = sp.symbols("p_x p_y phi", real=True)
t = sp.Symbol("t", real=True)  # tan(phi/2), Eq. 9

# Top variables: active and passive joint angles, the platform pose.
theta1 = list(sp.symbols("theta_11 theta_21 theta_31", real=True))
theta2 = list(sp.symbols("theta_12 theta_22 theta_32", real=True))
q_x, q_y, q_z = sp.symbols("q_x q_y q_z", real=True)
psi_x, psi_y, psi_z = sp.symbols("psi_x psi_y psi_z", real=True)

# cos/sin of the angles as inputs of the kernels the C solvers iterate with: the trig
# is carried along each Newton step by angle addition, so those kernels need none.
cos_phi, sin_phi = sp.symbols("cos_phi sin_phi", real=True)
cos1 = list(sp.symbols("cos_theta_11 cos_theta_21 cos_theta_31", real=True))
sin1 = list(sp.symbols("sin_theta_11 sin_theta_21 sin_theta_31", real=True))
cos2 = list(sp.symbols("cos_theta_12 cos_theta_22 cos_theta_32", real=True))
sin2 = list(sp.symbols("sin_theta_12 sin_theta_22 sin_theta_32", real=True))


def u_vec(i):
    """Slider i's rail direction u_i as a 2-vector (unit length is the geometry's job)."""
    return u[i]


def rot2(angle):
    """Planar rotation R(phi) of T_sb (paper, before Eq. 1)."""
    c, s = sp.cos(angle), sp.sin(angle)
    return sp.Matrix([[c, -s], [s, c]])


def cross2(v, w):
    """Planar cross product v x w (a scalar)."""
    return v[0] * w[1] - v[1] * w[0]


def of_trig(expr, angles, cos_syms, sin_syms):
    """expr with cos/sin of each angle replaced by the matching symbols; none may be left."""
    sub = {sp.cos(x): c for x, c in zip(angles, cos_syms, strict=True)}
    sub |= {sp.sin(x): s for x, s in zip(angles, sin_syms, strict=True)}
    out = sp.sympify(expr).xreplace(sub)
    assert not set(angles) & out.free_symbols, f"{set(angles) & out.free_symbols} left"
    return out
