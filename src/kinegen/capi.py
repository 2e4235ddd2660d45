"""The C public API in one table: every public function's ports, fail struct and costs.

From ``FUNCTIONS`` come the header's prototypes and per-function operation counts
(backends/c.py renders them into templates/c/kinematics.h.j2), the ctypes specs of
kinegen.cwrap (and with them the batch shim and the target harness's function order).
The plain C definitions (src/kinegen/plain/*.c) are written by hand: tests/test_c_api.py
checks that they, the rendered header and cwrap agree with this table.

A port size is an integer count, "M*k" (k values per bottom mode, kg_real poses[M][k]) or
"T*k" (per top mode); "T*1" is one value per top mode (kg_real accuracy[T]).
"""

from typing import NamedTuple


class Port(NamedTuple):
    name: str  # the C parameter name
    size: str = "3"
    kind: str = "r"  # "r": kg_real values, "i": one int
    nullable: bool = False  # an input that may be NULL


class Function(NamedTuple):
    name: str  # without the geometry prefix
    inputs: tuple[Port, ...]
    outputs: tuple[Port, ...]
    fail: bool = True  # takes a <name>_fail *fail last
    # The kernels it evaluates, for the header's operation counts: (kernel, how often);
    # None: the header prints no operation counts for it.
    kernels: tuple[tuple[str, str], ...] | None = None
    solver: str = ""  # the math the solvers add around the kernels (libm, 3x3 solves)


_BOTTOM_FK = (
    ("bottom_poly", "1"),
    ("bottom_from_t", "per root"),
    (
        "bottom_residual_trig",
        "2 per root, <= 6 in float (+5, <= 6 in float, from previous; float stops once converged)",
    ),
)
_TOP_FK = (
    ("top_biquadratic", "1"),
    ("top_pair_forms", "1"),
    ("top_resultant_x1", "1"),
    ("top_constraints_trig", "per Newton iteration, + 1 per start"),
    ("top_fk_terms", "per mode"),
)
_BOTTOM_IK = (("bottom_ik_terms", "1"), ("bottom_mode_terms", "1"))
_MODE_TRIG = (("bottom_mode_terms_trig", "per root"),)
_BOTTOM_FK_ALL_MATH = (
    "the real-root cascade; per root 1 atan, 4 div, 2 adjugate 3x3 solves, "
    "2 polynomial sin/cos updates of phi, 1 adjugate inverse norm (the certificate)"
)
_TOP_FK_ALL_MATH = (
    "3 sin + 3 cos; 9 complex 6x6 determinants (Gaussian elimination) "
    "and a 17-point inverse DFT; the real-root cascade of degree 16; per root 1 atan, "
    "4 atan2 + 4 acos + 6 sqrt (back-substitution); per Newton iteration 1 adjugate 3x3 "
    "solve and polynomial sin/cos updates of theta_i2 (libm beyond 0.05 rad); "
    "per mode 3 atan2"
)


def _r(name, size="3", nullable=False):
    return Port(name, size, "r", nullable)


def _i(name):
    return Port(name, "1", "i")


# In the header's order (the batch shim's and the target harness's function numbers).
FUNCTIONS = (
    Function("bottom_ik", (_r("pose"),), (_r("d"),), True, _BOTTOM_IK, "3 sqrt"),
    Function(
        "bottom_fk_all",
        (_r("d"),),
        (_r("poses", "M*3"), _i("n_modes")),
        True,
        _BOTTOM_FK,
        _BOTTOM_FK_ALL_MATH,
    ),
    Function(
        "bottom_fk",
        (_r("d"),),
        (_r("pose"),),
        True,
        _BOTTOM_FK + _MODE_TRIG,
        "as bottom_fk_all, + 1 fmod per root (angle wrap)",
    ),
    Function("bottom_fk_nearest", (_r("d"), _r("previous")), (_r("pose"),)),
    Function("top_ik", (_r("pose"),), (_r("theta1"),), True, (("top_ik_solution", "1"),), "none"),
    Function("top_ik_full", (_r("pose"),), (_r("theta", "6"),)),
    Function(
        "top_fk_joints",
        (_r("theta1"), _r("seed", nullable=True)),
        (_r("theta2"), _i("iterations")),
    ),
    Function(
        "top_fk_all",
        (_r("theta1"),),
        (_r("poses", "T*3"), _r("theta2", "T*3"), _r("accuracy", "T*1"), _i("n_modes")),
        True,
        _TOP_FK,
        _TOP_FK_ALL_MATH,
    ),
    Function(
        "top_fk",
        (_r("theta1"),),
        (_r("pose"),),
        True,
        _TOP_FK,
        "as top_fk_all without the atan2 per mode; 1 fmod per mode beyond |psi_z| = pi/2",
    ),
    Function("top_fk_nearest", (_r("theta1"), _r("previous")), (_r("pose"),)),
    Function("top_fk6", (_r("theta1"), _r("previous", nullable=True)), (_r("pose6", "6"),)),
    Function("parasitic", (_r("top_pose"),), (_r("out"),), False),
    Function(
        "ik",
        (_r("pose", "6"),),
        (_r("q", "6"),),
        True,
        _BOTTOM_IK + (("top_ik_solution", "1"),),
        "3 sqrt",
    ),
    Function(
        "fk",
        (_r("q", "6"),),
        (_r("pose", "6"),),
        True,
        _BOTTOM_FK + _MODE_TRIG + _TOP_FK,
        "as bottom_fk and top_fk",
    ),
    Function("fk_nearest", (_r("q", "6"), _r("previous", "6")), (_r("pose", "6"),)),
    Function(
        "transform",
        (_r("pose", "6"),),
        (_r("T_sc", "16"),),
        False,
        (("robot_transform", "1"),),
        "none",
    ),
    Function("needle_tip", (_r("pose", "6"),), (_r("tip"),), False),
    Function(
        "jacobian",
        (_r("q", "6"), _r("pose", "6")),
        (_r("J_pose", "36"), _r("J_twist", "36"), _r("dets", "4")),
        True,
        (("bottom_jacobian", "1"), ("top_jacobian", "1"), ("robot_twist_map", "1")),
        "a 6x6 by 6x6 product (216 mul)",
    ),
    Function("singularity", (_r("q", "6"), _r("pose", "6")), (_r("dets", "4"),), False),
)

# Helpers outside the batch table (no rows, no status): name -> (return type, parameters).
HELPERS = {
    "status_name": ("const char *", "int status"),
    "limit_name": ("const char *", "int limit"),
    "real_size": ("int ", "void"),
}

LINE = 100  # a prototype longer than this wraps, its continuation under the first parameter


def _dims(size, upper):
    """C array dimensions of a port size: "3" -> [3], "M*3" -> [<U>_BOTTOM_MODES][3]."""
    if size[:2] in ("M*", "T*"):
        modes = f"[{upper}_{'BOTTOM' if size[0] == 'M' else 'TOP'}_MODES]"
        return modes + ("" if size[2:] == "1" else f"[{size[2:]}]")
    return f"[{size}]"


def parameters(fn, prefix):
    """The C parameter declarations of a public function, in order."""
    upper = prefix.upper()
    params = [f"const kg_real {p.name}{_dims(p.size, upper)}" for p in fn.inputs]
    for p in fn.outputs:
        params.append(
            f"int *{p.name}" if p.kind == "i" else f"kg_real {p.name}{_dims(p.size, upper)}"
        )
    if fn.fail:
        params.append(f"{prefix}_fail *fail")
    return params


def prototype(head, params):
    """``head(params);`` wrapped at LINE columns, continuations under the first parameter."""
    lines, line = [], head + "("
    for k, p in enumerate(params):
        piece = p + (", " if k < len(params) - 1 else ");")
        if len(line) + len(piece.rstrip()) > LINE and not line.endswith("("):
            lines.append(line.rstrip())
            line = " " * (len(head) + 1)
        line += piece
    return "\n".join([*lines, line])


def prototypes(prefix):
    """{name: the header's prototype} of every public function and helper."""
    out = {f.name: prototype(f"int {prefix}_{f.name}", parameters(f, prefix)) for f in FUNCTIONS}
    for name, (ret, params) in HELPERS.items():
        out[name] = f"{ret}{prefix}_{name}({params});"
    return out


def specs():
    """cwrap's SPECS: name -> (inputs [(size, nullable)], outputs [(kind, size)], fail)."""
    return {
        f.name: (
            [(int(p.size), p.nullable) for p in f.inputs],
            [(p.kind, p.size) for p in f.outputs],
            f.fail,
        )
        for f in FUNCTIONS
    }
