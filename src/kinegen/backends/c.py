"""C backend: one header, one source and a Makefile per geometry, for firmware.

The kernels are printed by ``KinegenCPrinter`` (C99, every literal through ``KG_C``
and every function through a ``KG_*`` macro, so one switch selects float or double);
the solvers around them are plain C (src/kinegen/plain/*.c, PLAIN_ORDER), inlined
into templates/c/kinematics.c.j2, and follow the NumPy backend's plain modules.
``check`` compiles the generated C and compares it with the NumPy module (used by
``kinegen build``).
"""

import math

import numpy as np
import sympy as sp
from sympy.printing.c import C99CodePrinter

from .. import capi
from ..plain import c_source
from .common import base_context, used_kernels

NAME = "c"
TEMPLATES = {
    "kinematics.h.j2": "{name}_kinematics.h",
    "kinematics.c.j2": "{name}_kinematics.c",
    "example.c.j2": "{name}_example.c",
    "Makefile.j2": "Makefile",
    "CMakeLists.txt.j2": "CMakeLists.txt",
    "target/harness.c.j2": "target/{name}_target.c",
    "target/startup.c.j2": "target/startup.c",
    "target/link.ld.j2": "target/link.ld",
}

# Math functions the kernels may call, and the macro each one prints as.
MACROS = {
    "sin": "KG_SIN",
    "cos": "KG_COS",
    "tan": "KG_TAN",
    "asin": "KG_ASIN",
    "acos": "KG_ACOS",
    "atan": "KG_ATAN",
    "atan2": "KG_ATAN2",
    "exp": "KG_EXP",
    "log": "KG_LOG",
    "Abs": "KG_FABS",
}


def c_real(value):
    """A literal in the scalar type: KG_C(1.2345678901234567) (17 significant digits)."""
    text = f"{float(value):.17g}"
    if "e" not in text and "." not in text and "n" not in text:
        text += ".0"
    elif "e" in text and "." not in text.split("e")[0]:
        mant, exp = text.split("e")
        text = f"{mant}.0e{exp}"
    return f"KG_C({text})"


class KinegenCPrinter(C99CodePrinter):
    """C99 printing for both scalar types: literals via KG_C, functions via KG_* macros,
    small integer powers as products (no pow() on a microcontroller)."""

    def _print_Float(self, expr):
        return c_real(expr)

    def _print_Integer(self, expr):
        return c_real(int(expr))

    def _print_Rational(self, expr):
        return c_real(float(expr))

    def _print_Zero(self, expr):
        return c_real(0)

    def _print_One(self, expr):
        return c_real(1)

    def _print_NegativeOne(self, expr):
        return c_real(-1)

    def _print_Half(self, expr):
        return c_real(0.5)

    def _print_Pi(self, expr):
        return c_real(sp.pi.evalf(20))

    def _macro(self, expr):
        args = ", ".join(self._print(a) for a in expr.args)
        return f"{MACROS[type(expr).__name__]}({args})"

    _print_sin = _print_cos = _print_tan = _macro
    _print_asin = _print_acos = _print_atan = _print_atan2 = _macro
    _print_exp = _print_log = _print_Abs = _macro

    def _product(self, base, n):
        b = self._print(base)
        if not (base.is_Symbol or base.is_Function):
            b = f"({b})"
        if n == 1:
            return b
        if n == 4:
            return f"(({b}*{b})*({b}*{b}))"
        return "(" + "*".join([b] * n) + ")"

    def _print_Pow(self, expr):
        base, e = expr.base, expr.exp
        if not e.is_number:
            raise ValueError(f"kinegen C printer: symbolic exponent in {expr}")
        twice = float(2 * e)
        if twice != round(twice) or abs(twice) > 16:
            raise ValueError(f"kinegen C printer: exponent {e} is not a small half-integer")
        twice = int(round(twice))
        root = f"KG_SQRT({self._print(base)})" if twice % 2 else None
        whole = abs(twice) // 2
        factors = ([self._product(base, whole)] if whole else []) + ([root] if root else [])
        value = "*".join(factors) if factors else c_real(1)
        if len(factors) > 1:
            value = f"({value})"
        return f"({c_real(1)}/{value})" if twice < 0 else value


def _kernel_extra(kernel, printed):
    """Input symbols a kernel never reads (to be marked (void) for -Wunused)."""
    exprs = [e for _, e in kernel.body] + [e for p in kernel.outputs for e in p.items]
    used = set()
    for e in exprs:
        used |= {str(s) for s in sp.sympify(e).free_symbols}
    printed["unused"] = [str(s) for p in kernel.inputs for s in p.items if str(s) not in used]
    return printed


# The plain C solver sources (src/kinegen/plain/<name>.c), inlined after the kernels in
# this order (each uses only those before it); roots.c is inlined apart, once per degree.
PLAIN_ORDER = (
    "results",
    "linalg3",
    "step_trig",
    "bottom_ik",
    "bottom_fk",
    "top_ik",
    "top_newton",
    "top_global",
    "top_modes",
    "top_ff",
    "top_tracking",
    "top_window",
    "top_fk",
    "whole_robot",
)


# Kernels only the double build calls (the float top FK scans theta_22 instead of
# finding the resultant's roots): compiled #ifndef KG_USE_FLOAT.
DOUBLE_ONLY_KERNELS = ("top_biquadratic", "top_resultant_x1")


def _costs(ops):
    """{function: [kernel parts..., the solver's part]} of every function with counts."""
    out = {}
    for fn in capi.FUNCTIONS:
        if fn.kernels is None:
            continue
        out[fn.name] = [
            {"kernel": k, "times": times, "ops": ops[k], "text": _ops_text(ops[k])}
            for k, times in fn.kernels
        ]
        out[fn.name].append({"kernel": "solver", "times": "", "ops": {}, "text": fn.solver})
    return out


def _ops_text(ops):
    """'add/sub 3, mul 4, div 0, sqrt 1, pow 2 (as mul), trig 2 (sin 1, cos 1)'."""
    add = ops.get("ADD", 0) + ops.get("SUB", 0) + ops.get("NEG", 0)
    trig_names = ["SIN", "COS", "TAN", "ASIN", "ACOS", "ATAN", "ATAN2"]
    trig = {n.lower(): ops[n] for n in trig_names if ops.get(n)}
    trig_text = ", ".join(f"{k} {v}" for k, v in trig.items())
    sqrt = ops.get("SQRT", 0)
    text = f"add/sub {add}, mul {ops.get('MUL', 0)}, div {ops.get('DIV', 0)}, sqrt {sqrt}, "
    text += f"pow {ops.get('POW', 0) - sqrt} (as mul), trig {sum(trig.values())}"
    return text + (f" ({trig_text})" if trig_text else "")


def _with_sqrt(kernel, ops):
    """Kernel.op_count() counts x**(1/2) as POW: count the square roots apart."""
    exprs = [e for _, e in kernel.body] + [e for p in kernel.outputs for e in p.items]
    n = 0
    for e in exprs:
        for node in sp.preorder_traversal(sp.sympify(e)):
            if node.is_Pow and node.exp.is_number and (2 * node.exp).is_odd:
                n += 1
    return dict(ops, SQRT=n)


def context(desc):
    printer = KinegenCPrinter()
    ctx = base_context(desc, printer, NAME)
    for kernel, printed in zip(used_kernels(desc, NAME), ctx["kernels"], strict=True):
        _kernel_extra(kernel, printed)
        printed["ops"] = _with_sqrt(kernel, printed["ops"])
        printed["ops_text"] = _ops_text(printed["ops"])
    ops = {k["name"]: k["ops"] for k in ctx["kernels"]}
    c = desc.constants
    ctx.update(
        plain={name: c_source(name) for name in (*PLAIN_ORDER, "roots")},
        plain_order=PLAIN_ORDER,
        prefix=desc.name,
        PREFIX=desc.name.upper(),
        modes=c["poly_degree"] + 1,
        costs=_costs(ops),
        prototypes=capi.prototypes(desc.name),
        target_counts=_target_counts(desc),
        lit={
            k: ([c_real(x) for x in v] if isinstance(v, list) else c_real(v))
            for k, v in c.items()
            if isinstance(v, (int, float, list))
        },
    )
    # The float certificate's constants as {hi, lo}: float(x) and float(x - hi).
    ctx["ff"] = {
        k: ["{" + ", ".join(c_real(h) for h in _float_float(x)) + "}" for x in v]
        for k, v in c.items()
        if k.startswith("top_ff_")
    }
    # The C top FK (double) solves in u = tan(theta_22 / 2), x = (u + t) / (1 - t u).
    ctx["lit"]["top_rotate_t"] = c_real(math.tan(-c["top_offset"] / 2))
    ctx["lit"]["top_span"] = c_real(math.sqrt(c["top_residual_scale"]))  # mm: a leg's span
    ctx["double_only_kernels"] = DOUBLE_ONLY_KERNELS
    return ctx


def _float_float(x):
    """(hi, lo): the float nearest x and the float nearest the rest (2^-48 relative)."""
    hi = float(np.float32(x))
    return hi, float(np.float32(x - hi))


def _target_counts(desc):
    """Measured instructions per call on the targets for this exact geometry (written by
    benchmarks/bench_target.py --write into target_counts.py), or None."""
    from .target_counts import COUNTS

    entry = COUNTS.get(desc.geometry_sha256)
    if entry is None:
        return None
    rows = []
    for name, m4 in entry["m4"].items():
        rows.append({"name": name, "cells": [f"{v:,}" for v in (*m4, *entry["m7"][name])]})
    return {"rows": rows, "sample": entry["sample"]}


def check(folder, kin, rng, n):
    """Compile the generated C and compare it with the NumPy module on n random rows."""
    from .. import cbuild

    return cbuild.check(folder, kin, rng, n)
