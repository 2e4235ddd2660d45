"""The backend-neutral description of one geometry's kinematics.

Each ``Kernel`` is a straight-line function: named inputs (each a list of symbols),
named outputs (each a list of expressions, row-major), and the body of common
subexpressions SymPy's ``cse`` found. Geometry numbers are substituted here. The
``Description`` adds the numbers the solvers need (limits, working-mode signs at
home, seeds). Templates read only this: nothing here knows C, NumPy or CasADi.
"""

from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

from . import bottom, robot, top, velocity
from .symbols import (
    cos1,
    cos2,
    cos_phi,
    d,
    of_trig,
    p_x,
    p_y,
    phi,
    psi_x,
    psi_y,
    psi_z,
    q_z,
    sin1,
    sin2,
    sin_phi,
    t,
    theta1,
    theta2,
)


@dataclass
class Port:
    """A named array of a kernel: its symbols (inputs) or expressions (outputs)."""

    name: str
    shape: tuple
    items: list
    doc: str

    @property
    def size(self):
        return len(self.items)


@dataclass
class Kernel:
    name: str
    doc: str
    inputs: list
    outputs: list
    body: list = field(default_factory=list)  # [(temporary symbol, expression)]
    backends: tuple = ()  # the backends that call it (KERNEL_BACKENDS)

    def op_count(self):
        """Counts of each operation (ADD, MUL, DIV, POW, SIN, ...) over the body."""
        exprs = [e for _, e in self.body] + [e for p in self.outputs for e in p.items]
        counts = {}
        for e in exprs:
            visual = sp.count_ops(e, visual=True)
            for term in sp.Add.make_args(visual):
                coeff, op = term.as_coeff_Mul()
                if op != 0 and op.is_Symbol:
                    counts[op.name] = counts.get(op.name, 0) + int(coeff)
        return dict(sorted(counts.items()))


@dataclass
class Description:
    name: str
    geometry_sha256: str
    kernels: list
    constants: dict  # name -> float, int or list of them
    info: dict  # derivation facts for reports (degrees, removed factors)

    def kernel(self, name):
        return next(k for k in self.kernels if k.name == name)


def _port(name, items, doc):
    items = list(items)
    if isinstance(items[0], sp.MatrixBase) or hasattr(items[0], "shape"):
        raise TypeError("flatten matrices before making a port")
    return Port(name, (len(items),), items, doc)


def _matrix_port(name, matrix, doc):
    m = sp.Matrix(matrix)
    return Port(name, tuple(m.shape), list(m), doc)


def _of_trig(name, doc, inputs, outputs, trig):
    """A kernel of ``outputs`` (ports in angles) over cos/sin inputs: every cos/sin of
    the angles in ``trig`` = (angles, cos symbols, sin symbols) replaced."""
    ported = [Port(p.name, p.shape, [of_trig(e, *trig) for e in p.items], p.doc) for p in outputs]
    return Kernel(name, doc, _inputs(*inputs), ported)


def _number(name, value):
    """A geometry value as SymPy substitutes it: angles (degrees, ``*_deg*``) that are
    multiples of 15 deg and the plane sign exactly (120 deg stays 2 pi / 3: the symmetric
    design's cancellations stay exact), everything else as 17-digit floats."""
    if ("_deg" in name or name == "plane_sign") and float(value) % 15.0 == 0.0:
        return sp.Integer(int(value))
    return sp.Float(value, 17)


def _lower(kernel, values):
    """Substitute the geometry's numbers, then share common subexpressions."""
    subs = {sp.Symbol(k, **_assumptions(k)): _number(k, v) for k, v in values.items()}
    exprs = [
        _unit_floats(_float_constants(e.xreplace(subs))) for p in kernel.outputs for e in p.items
    ]
    body, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("w"), order="none")
    kernel.body = body
    k = 0
    for port in kernel.outputs:
        port.items, k = reduced[k : k + port.size], k + port.size
    return kernel


def _float_constants(expr):
    """Irrational constants (sqrt(3), pi, cos(2)) as 17-digit floats; exponents stay exact.

    One pass over the candidate nodes (numeric powers, functions, pi): Expr.replace with
    an is_number predicate asked the assumptions system at every node, minutes on the
    per-leg IK terms."""
    reps = {
        a: sp.Float(a.evalf(20), 17)
        for a in expr.atoms(sp.Pow, sp.Function, sp.NumberSymbol)
        if not a.free_symbols and not a.is_Rational and a.is_real
    }
    return expr.xreplace(reps) if reps else expr


def _unit_floats(expr):
    """Factors 1.0 and -1.0 (a ratio of equal lengths, a unit rail direction) as exact
    1 and -1, which SymPy then drops: no ``1.0*x`` in the generated code."""
    return expr.replace(
        lambda x: x.is_Float and abs(float(x)) == 1.0, lambda x: sp.Integer(int(float(x)))
    )


def _assumptions(name):
    # Symbols compare by name and assumptions: mirror those of symbols.py.
    if name.startswith(("rho_", "r_", "l_", "needle")):
        return {"positive": True}
    return {"real": True}


POSE_B = ("pose", (p_x, p_y, phi), "bottom pose p_x, p_y [mm], phi [rad]")
SLIDERS = ("d", tuple(d), "slider displacements d_1..d_3 [mm]")
POSE_T = ("pose", (q_z, psi_x, psi_y), "top pose q_z [mm], psi_x, psi_y [rad]")
ACTIVE = ("theta1", tuple(theta1), "active angles theta_11..theta_31 [rad]")
PASSIVE = ("theta2", tuple(theta2), "passive angles theta_12..theta_32 [rad]")
POSE6 = ("pose", robot.POSE, "p_x, p_y [mm], phi [rad], q_z [mm], psi_x, psi_y [rad]")
# The same quantities with cos/sin in place of the angles (the C solvers' kernels).
POSE_B_TRIG = ("pose_cs", (p_x, p_y, cos_phi, sin_phi), "p_x, p_y [mm], cos(phi), sin(phi)")
JOINTS_TRIG = (
    ("cos1", tuple(cos1), "cos(theta_i1)"),
    ("sin1", tuple(sin1), "sin(theta_i1)"),
    ("cos2", tuple(cos2), "cos(theta_i2)"),
    ("sin2", tuple(sin2), "sin(theta_i2)"),
)
PHI_TRIG = ([phi], [cos_phi], [sin_phi])
THETA_TRIG = (theta1 + theta2, cos1 + cos2, sin1 + sin2)


def _inputs(*ports):
    # A port named like one of its symbols would be shadowed when unpacked.
    assert all(n not in {str(x) for x in s} for n, s, _ in ports)
    return [Port(n, (len(s),), list(s), doc) for n, s, doc in ports]


ANGLE_NAMES = tuple(
    [f"{k}_{i}" for k in ("alpha_deg", "beta_deg", "o_deg") for i in (1, 2, 3)] + ["plane_sign"]
)


def angle_key(values):
    """The part of a geometry's values the derivation fixes first (top.fixed_angles):
    the angles, which length families have equal legs (their pattern, not values: they
    stay symbols) and the numbers of those whose legs differ."""
    lengths = []
    for fam in top.LENGTHS:
        legs = [float(values[x.name]) for x in fam]
        if len(set(legs)) == 1:
            lengths.append((fam[0].name, None))
        else:
            lengths += [(x.name, v) for x, v in zip(fam, legs, strict=True)]
    return tuple((k, float(values[k])) for k in ANGLE_NAMES) + tuple(lengths)


# The paper's design: legs and platform joints at 0, 120, 240 deg, no encoder zeros.
PAPER_ANGLES = tuple(
    [(f"{k}_{i + 1}", 120.0 * i) for k in ("alpha_deg", "beta_deg") for i in range(3)]
    + [(f"o_deg_{i + 1}", 0.0) for i in range(3)]
    + [("plane_sign", 1.0)]
    + [(name, None) for name in ("r_b1", "r_c1", "l_11", "l_21")]
)


def symbolic_kernels(angles=PAPER_ANGLES):
    """Every kernel in the geometry's length symbols, for the legs' angles ``angles``
    (angle_key of a geometry; default: the paper's design)."""
    return _symbolic_kernels(tuple(angles))


@lru_cache(maxsize=4)
def _symbolic_kernels(angles):
    key = dict(angles)
    values = {k: v for k, v in key.items() if k in ANGLE_NAMES}
    for fam in top.LENGTHS:
        if key.get(fam[0].name, 0.0) is None:  # an alike family: equal placeholder values
            values |= {x.name: 1.0 for x in fam}
        elif fam[0].name in key:
            values |= {x.name: key[x.name] for x in fam}
    with top.fixed_angles(values):
        return _derive_kernels()


symbolic_kernels.cache_clear = lambda: _symbolic_kernels.cache_clear()  # type: ignore[attr-defined]


def _derive_kernels():
    ks = []
    proj, disc = bottom.inverse_kinematics_terms()
    ks.append(
        Kernel(
            "bottom_ik_terms",
            "Per leg, d_i = proj_i - side_i sqrt(disc_i) (Eqs. 3-5); disc < 0: unreachable.",
            _inputs(POSE_B),
            [_port("proj", proj, "w_i . u [mm]"), _port("disc", disc, "rho^2 - (w x u)^2")],
        )
    )
    fx, fd = bottom.constraint_jacobians()
    residual = Kernel(
        "bottom_residual",
        "Loop closure F_i = |c_i|^2 - rho_i^2 and dF/dpose, for Newton polishing.",
        _inputs(SLIDERS, POSE_B),
        [
            _port("F", bottom.loop_closure(), "residuals [mm^2]"),
            _matrix_port("F_pose", fx, "dF/d(p_x, p_y, phi)"),
        ],
    )
    mode_terms = Kernel(
        "bottom_mode_terms",
        "docs/conventions.md's bottom working-mode quantities: rule 1 sides, rule 2 det A, rule 3.",
        _inputs(SLIDERS, POSE_B),
        [
            _port("side", bottom.rod_sides(), "(B_i - s_i) . u [mm]"),
            _port("det_a", [velocity.determinant(bottom.type2_matrix(), "a")], "det A"),
            _port(
                "offset",
                bottom.rail_offsets(),
                "(B_i - a_k) x u_k, joints i = 1..3 for slider k = 1's line, then k = 2's [mm]",
            ),
        ],
    )
    ks += [
        residual,
        _of_trig(
            "bottom_residual_trig",
            "bottom_residual of cos/sin(phi): the FK's Newton polish (no trig inside).",
            (SLIDERS, POSE_B_TRIG),
            residual.outputs,
            PHI_TRIG,
        ),
        mode_terms,
        _of_trig(
            "bottom_mode_terms_trig",
            "bottom_mode_terms of cos/sin(phi): the FK's working-mode test per root.",
            (SLIDERS, POSE_B_TRIG),
            mode_terms.outputs,
            PHI_TRIG,
        ),
    ]
    jb, det_bx, det_bd = velocity.implicit_jacobian(fx, fd, "b")
    ks.append(
        Kernel(
            "bottom_jacobian",
            "pose_dot = J d_dot; det_pose = 0: type II singular, det_d = 0: type I.",
            _inputs(SLIDERS, POSE_B),
            [
                _matrix_port("J", jb, "d(p_x, p_y, phi)/d(d_1, d_2, d_3)"),
                _port("det_pose", [det_bx], "det dF/dpose"),
                _port("det_d", [det_bd], "det dF/dd"),
            ],
        )
    )
    qx, qy, pz, _ = top.parasitic_motion()
    ks.append(
        Kernel(
            "top_parasitic",
            "Parasitic q_x, q_y, psi_z of the top pose (Eqs. 13-15, as derived).",
            _inputs(POSE_T),
            [_port("parasitic", [qx.subs(psi_z, pz), qy.subs(psi_z, pz), pz], "q_x, q_y, psi_z")],
        )
    )
    ks.append(
        Kernel(
            "top_parasitic_q",
            "q_x, q_y of (q_z, psi_x, psi_y) and a given psi_z (Eqs. 13-14): the parasitic "
            "shift of any assembly mode, psi_z on whichever branch.",
            _inputs(POSE_T, ("yaw", (psi_z,), "psi_z [rad]")),
            [_port("q", [qx, qy], "q_x, q_y [mm]")],
        )
    )
    legs = top.ik_leg_terms()
    unit = [(rho / sp.sqrt(rho**2 + h**2), h / sp.sqrt(rho**2 + h**2)) for rho, h, _, _ in legs]
    ks.append(
        Kernel(
            "top_ik_terms",
            "theta_i1 = acos(k1_i) - elev_i, theta_i2 = -acos(k2_i) - elev_i (Eq. 20, ours); "
            "cos/sin(elev) let the C FK seed take cos/sin(theta_i2) without trig.",
            _inputs(POSE_T),
            [
                _port("k1", [leg[2] for leg in legs], "law-of-cosines argument, knee"),
                _port("k2", [leg[3] for leg in legs], "law-of-cosines argument, S joint"),
                _port("elev", [sp.atan2(leg[1], leg[0]) for leg in legs], "atan2(h, rho)"),
                _port("cos_elev", [u[0] for u in unit], "rho / |(rho, h)|"),
                _port("sin_elev", [u[1] for u in unit], "h / |(rho, h)|"),
            ],
        )
    )
    ks.append(
        Kernel(
            "top_level_seed",
            "cos(theta_i2) of the level platform at theta_i1: the FK seed's fallback.",
            _inputs(ACTIVE),
            [_port("cos2", top.level_seed_cos(), "cos(theta_i2), unclipped")],
        )
    )
    F, JF = top.distance_constraints()
    constraints = Kernel(
        "top_constraints",
        "D_1..D_3 (Eqs. 21-23) and dD/dtheta_i2 (Eq. 25) for Newton's method.",
        _inputs(ACTIVE, PASSIVE),
        [
            _port("D", list(F), "squared S-joint distances - |c_i - c_j|^2 [mm^2]"),
            _matrix_port("D_theta2", JF, "dD/dtheta_i2"),
            _port("det", [velocity.determinant(JF, "d")], "det dD/dtheta_i2"),
        ],
    )
    ks.append(constraints)
    qc, rot, psi = top.pose_from_joints()
    ks.append(
        Kernel(
            "top_pose_from_joints",
            "(q, psi) of the platform from the spherical joints O_i3 of the legs.",
            _inputs(ACTIVE, PASSIVE),
            [_port("pose6", list(qc) + list(psi), "q_x, q_y, q_z [mm], psi_x, psi_y, psi_z")],
        )
    )
    ks.append(
        Kernel(
            "top_mode_terms",
            "docs/conventions.md's top working-mode and limit quantities for a solved leg set.",
            _inputs(ACTIVE, PASSIVE, ("psi", (psi_x, psi_y, psi_z), "psi_x, psi_y, psi_z")),
            [
                _port("knee", top.knee_signs(), "sin(theta_i1 - theta_i2), > 0: outward"),
                _port("s_above", top.s_joint_heights(), "O_i3 above O_i2 [mm]"),
                _port("cos_tilt", [top.rotation()[2, 2]], "z_c . z_b"),
                _matrix_port("link_c", top.upper_links_in_platform(), "r_i2 / l_2 in {c}"),
            ],
        )
    )
    k1, k2, theta, knees, heights, tilt, links, det_d = top.ik_solution_terms()
    ks.append(
        Kernel(
            "top_ik_solution",
            "top_ik_terms, top_parasitic, top_mode_terms and det of top_constraints fused "
            "at theta = (acos(k1) - elev, -acos(k2) - elev); valid where |k1|, |k2| <= 1.",
            _inputs(POSE_T),
            [
                _port("k1", k1, "law-of-cosines argument, knee"),
                _port("k2", k2, "law-of-cosines argument, S joint"),
                _port("theta", theta, "theta_11..theta_31, theta_12..theta_32 [rad]"),
                _port("knee", knees, "sin(theta_i1 - theta_i2), > 0: outward"),
                _port("s_above", heights, "O_i3 above O_i2 [mm]"),
                _port("cos_tilt", [tilt], "z_c . z_b"),
                _matrix_port("link_c", links, "r_i2 / l_2 in {c}"),
                _port("det", [det_d], "det dD/dtheta_i2"),
            ],
        )
    )
    pose6, knees, heights, tilt, links, cos_sum = top.fk_check_terms()
    ks.append(
        _of_trig(
            "top_fk_terms",
            "top_pose_from_joints and top_mode_terms fused for solved joints, of the "
            "joints' cos/sin (Newton's), the rotation from the joint triangle.",
            JOINTS_TRIG,
            [
                _port("pose6", pose6, "q_x, q_y, q_z [mm], psi_x, psi_y, psi_z"),
                _port("knee", knees, "sin(theta_i1 - theta_i2), > 0: outward"),
                _port("s_above", heights, "O_i3 above O_i2 [mm]"),
                _port("cos_tilt", [tilt], "z_c . z_b"),
                _matrix_port("link_c", links, "r_i2 / l_2 in {c}"),
                _port("cos_sum", [cos_sum], "cos(psi_x) + cos(psi_y)"),
            ],
            THETA_TRIG,
        )
    )
    ks.append(
        _of_trig(
            "top_constraints_trig",
            "top_constraints of the joints' cos/sin: Newton's per-iteration kernel.",
            JOINTS_TRIG,
            constraints.outputs,
            THETA_TRIG,
        )
    )
    ks += _top_elimination_kernels()
    gx, gt = top.constraint_jacobians()
    jt, det_tx, det_tt = velocity.implicit_jacobian(gx, gt, "t")
    ks.append(
        Kernel(
            "top_jacobian",
            "pose_dot = J theta1_dot; det_pose = 0: type II singular, det_theta = 0: type I.",
            _inputs(ACTIVE, POSE_T),
            [
                _matrix_port("J", jt, "d(q_z, psi_x, psi_y)/d(theta_11, theta_21, theta_31)"),
                _port("det_pose", [det_tx], "det dG/dpose"),
                _port("det_theta", [det_tt], "det dG/dtheta1"),
            ],
        )
    )
    t_sc = robot.transform()
    ks.append(
        Kernel(
            "robot_transform",
            "T_sc = T_sb T_bc (row-major 4x4) and the needle tip in {s}.",
            _inputs(POSE6),
            [
                _matrix_port("T_sc", t_sc, "end-effector pose in {s}"),
                _port("tip", list(robot.needle_tip(t_sc)), "needle tip in {s} [mm]"),
            ],
        )
    )
    ks.append(
        Kernel(
            "robot_twist_map",
            "M with (omega_s, v_tip) = M pose_dot; the whole-robot Jacobian is M diag(J_b, J_t).",
            _inputs(POSE6),
            [_matrix_port("M", robot.twist_map(), "twist of {c} per pose rate")],
        )
    )
    return ks


def _top_elimination_kernels():
    """The top FK's elimination (derivation/top.py): bilinear and biquadratic forms, R."""
    legs = top.design_legs()  # pair symbols -> this geometry file's symbols
    # cos/sin of the physical active angles (reading + o_i) in those of the readings
    trig = {sp.cos(theta1[i]): cos1[i] for i in range(3)} | {
        sp.sin(theta1[i]): sin1[i] for i in range(3)
    }
    phys = [[e.xreplace(trig) for e in top.active_trig(i)] for i in range(3)]
    forms = top.pair_forms([c for c, _ in phys], [s_ for _, s_ in phys])
    forms = {p: M.xreplace(legs) for p, M in forms.items()}
    biq = top.biquadratic_forms(forms)
    names = [f"{i + 1}{j + 1}" for i, j in top.PAIRS]
    trig1 = JOINTS_TRIG[:2]
    e12, e13, R = top.resultant_x1()
    return [
        Kernel(
            "top_pair_forms",
            "D_ij = v_i^T M_ij v_j, v = (1, cos, sin) of theta_i2, theta_j2 (Eqs. 21-23): "
            "the back-substitution's linear equations.",
            _inputs(*trig1),
            [
                _matrix_port(f"m{n}", forms[p], f"M_{n}")
                for n, p in zip(names, top.PAIRS, strict=True)
            ],
        ),
        Kernel(
            "top_biquadratic",
            "W_i W_j D_ij = sum E_ij[a, b] x_i^a x_j^b, x = tan((theta_2 - OFFSET) / 2), "
            "W = 1 + x^2.",
            _inputs(*trig1),
            [
                _matrix_port(f"e{n}", biq[p], f"E_{n}")
                for n, p in zip(names, top.PAIRS, strict=True)
            ],
        ),
        Kernel(
            "top_resultant_x1",
            "R[m, n], the coefficient of x2^m x3^n of Res_x1(W_1 W_2 D_12, W_1 W_3 D_13).",
            _inputs(("e12", tuple(e12), "E_12, row-major"), ("e13", tuple(e13), "E_13")),
            [_matrix_port("R", R, "5x5 coefficients")],
        ),
    ]


def _geometry_kernels(values):
    """Kernels that need the geometry's numbers before the derivation (Eqs. 6-9)."""
    uni = bottom.univariate_polynomial(values, t)
    poly = Kernel(
        "bottom_poly",
        f"Coefficients of the degree-{uni.degree} polynomial in t = tan(phi/2), highest "
        "first, and the divided-out t-free factor (zero: degenerate elimination).",
        _inputs(SLIDERS),
        [
            _port("coeffs", uni.coeffs, "polynomial coefficients"),
            _port("content", [uni.removed_content], "removed factor"),
        ],
    )
    back = Kernel(
        "bottom_from_t",
        "p = N / Delta at a root t (Cramer on F_2 - F_1, F_3 - F_1).",
        _inputs(SLIDERS, ("tan_half", (t,), "t = tan(phi/2)")),
        [_port("num", list(uni.p_num), "N_x, N_y"), _port("den", [uni.p_den], "Delta")],
    )
    return [poly, back], uni


def top_elimination_facts(values, cos_sin1=None):
    """top.elimination for this geometry's legs at one theta_i1 (exact rationals).

    cos_sin1 defaults to a fixed generic point (tan half-angles 1/3, -1/5, 2/7); the
    degrees found there hold for almost every theta_i1 (the solvers use the bound 16).
    """
    per_leg = elimination_values(values)
    if cos_sin1 is None:
        ts = [sp.Rational(1, 3), sp.Rational(-1, 5), sp.Rational(2, 7)]
        cos_sin1 = [((1 - t**2) / (1 + t**2), 2 * t / (1 + t**2)) for t in ts]
    return top.elimination(per_leg, cos_sin1)


# Every kernel, in the order of emission, with the backends whose solvers call it: a
# backend renders only its own (emission by use; tests/test_registry.py checks each
# entry against the calls in src/kinegen/plain/ and the C template). The C solvers take
# the *_trig forms of bottom_residual and top_constraints and fused top_ik_solution /
# top_fk_terms; CasADi's Newton takes the angle forms and top_pose_from_joints.
KERNEL_BACKENDS = {
    "bottom_ik_terms": ("c", "python", "casadi"),
    "bottom_poly": ("c", "python"),
    "bottom_from_t": ("c", "python"),
    "bottom_residual": ("python", "casadi"),
    "bottom_residual_trig": ("c",),
    "bottom_mode_terms": ("c", "python", "casadi"),
    "bottom_mode_terms_trig": ("c",),
    "bottom_jacobian": ("c", "python", "casadi"),
    "top_parasitic": ("c", "python", "casadi"),
    "top_parasitic_q": ("c", "python"),
    "top_ik_terms": ("c", "python", "casadi"),
    "top_level_seed": ("c", "python"),
    "top_constraints": ("python", "casadi"),
    "top_pose_from_joints": ("casadi",),
    "top_mode_terms": ("python", "casadi"),
    "top_jacobian": ("c", "python", "casadi"),
    "top_ik_solution": ("c", "python"),
    "top_fk_terms": ("c", "python"),
    "top_constraints_trig": ("c", "python"),
    "top_pair_forms": ("c", "python"),
    "top_biquadratic": ("c", "python"),
    "top_resultant_x1": ("c", "python"),
    "robot_transform": ("c", "python", "casadi"),
    "robot_twist_map": ("c", "python", "casadi"),
}


def elimination_values(values):
    """top.leg_symbols() name -> exact number for a geometry's values."""
    exact = {k: sp.Rational(repr(float(v))) for k, v in values.items()}
    names = {sp.Symbol(k, **_assumptions(k)): v for k, v in exact.items()}
    with top.fixed_angles(values):
        legs = top.design_legs()
    per_leg = {x.name: _exact_number(e.xreplace(names)) for x, e in legs.items()}
    return per_leg | {k: v for k, v in exact.items() if k[:3] in ("r_b", "l_1", "l_2")}


def _exact_number(e):
    """An exact number of e: cos(2 pi/3) stays -1/2; an irrational one is rounded to a
    rational at 30 digits (the elimination facts need exact arithmetic, not exact trig)."""
    e = sp.nsimplify(sp.simplify(e))
    return e if e.is_Rational else sp.Rational(str(sp.N(e, 30)))


def describe(geometry):
    """The full description of ``geometry`` (a kinegen.geometry.Geometry)."""
    import copy

    from .constants import solver_constants

    values = geometry.numeric_values()
    geo_kernels, uni = _geometry_kernels(values)
    kernels = [copy.deepcopy(k) for k in symbolic_kernels(angle_key(values))] + geo_kernels
    kernels = [_lower(k, values) for k in kernels]
    order = list(KERNEL_BACKENDS)
    kernels.sort(key=lambda k: order.index(k.name))
    for k in kernels:
        k.backends = KERNEL_BACKENDS[k.name]
    top_elim = top_elimination_facts(values)
    info = {
        "top_poly_degree": top_elim["degree"],
        "top_poly_raw_degree": top_elim["raw_degree"],
        "top_poly_removed_isotropic": top_elim["isotropic"],
        "poly_degree": uni.degree,
        "poly_raw_degree": uni.raw_degree,
        "poly_removed_isotropic": uni.removed_isotropic,
        "poly_removed_content": str(uni.removed_content),
    }
    desc = Description(geometry.name, geometry.sha256, kernels, {}, info)
    desc.constants = solver_constants(geometry, desc)
    return desc
