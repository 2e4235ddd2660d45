"""The knot's kinematics and its derivatives as compiled C, built once per geometry.

Three SX Functions of one knot hold all of the planner's nonlinear kinematics:
``knot`` (pose -> the 35 rows q, limits, tip, axis), ``knot_jac`` (their 35 x 6
Jacobian) and ``knot_hess`` (pose, mu -> the 6 x 6 Hessian of mu' knot(pose)). They are
printed by casadi.CodeGenerator, compiled with ``cc -O1`` into a shared library and
loaded with casadi.external; the library is cached under the kinegen cache folder,
named by the sha256 of its C source and the compiler command, so it is compiled once
per geometry and machine, not per plan (the C differs only when the geometry, CasADi
or this module does). Without a C compiler the SX Functions are used as they are
(the CasADi virtual machine, about 10 x slower per evaluation), and ``reason`` says so.
"""

import hashlib
import os
import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

import casadi

from . import limits

N_OUT = 6 + limits.N_LIMITS + 3 + 3  # q, limits, tip, axis: 35
FLAGS = ("-O1", "-fPIC", "-shared")
NAMES = ("knot", "knot_jac", "knot_hess")


def sx_kernels(module):
    """{name: SX Function} of one knot (see the module docstring)."""
    pose = casadi.SX.sym("pose", 6)
    mu = casadi.SX.sym("mu", N_OUT)
    out = casadi.vertcat(*limits.knot_function(module)(pose))
    hess = casadi.hessian(casadi.dot(mu, out), pose)[0]
    return {
        "knot": casadi.Function("knot", [pose], [out], ["pose"], ["out"]),
        "knot_jac": casadi.Function(
            "knot_jac", [pose], [casadi.jacobian(out, pose)], ["pose"], ["jac"]
        ),
        "knot_hess": casadi.Function(
            "knot_hess", [pose, mu], [casadi.densify(hess)], ["pose", "mu"], ["hess"]
        ),
    }


def _compiler():
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")


@lru_cache(maxsize=4)
def kernels(module):
    """({name: Function}, reason): the compiled kernels, or the SX ones and why."""
    lib, reason = _library(module)
    if lib is None:
        return sx_kernels(module), reason
    return {name: casadi.external(name, str(lib)) for name in NAMES}, ""


def library(module):
    """The compiled kernels' library (its name carries its C source's digest), or None."""
    return _library(module)[0]


@lru_cache(maxsize=4)
def _library(module):
    """(path of the compiled library, "") or (None, why not), compiled if not cached."""
    from ..cache import cache_root

    cc = _compiler()
    if cc is None or os.environ.get("KINEGEN_PLAN_NO_COMPILE"):
        return None, "no C compiler (or KINEGEN_PLAN_NO_COMPILE): the SX kernels"
    sx = sx_kernels(module)
    gen = casadi.CodeGenerator("kg_knot", {"with_header": False})
    for name in NAMES:
        gen.add(sx[name])
    # Under CasADi's naming convention for an external's Jacobian, so that CasADi can
    # differentiate the knot where it needs to on its own (the multipliers after a solve).
    jac = sx["knot"].jacobian()
    gen.add(
        casadi.Function(
            "jac_knot", jac.sx_in(), jac.call(jac.sx_in()), jac.name_in(), jac.name_out()
        )
    )
    source = gen.dump()
    digest = hashlib.sha256("\0".join([source, casadi.__version__, cc, *FLAGS]).encode())
    folder = cache_root() / "planning"
    lib = folder / f"knot-{digest.hexdigest()[:24]}.so"
    if not lib.is_file():
        try:
            _build(cc, source, folder, lib)
        except (OSError, subprocess.CalledProcessError) as err:
            return None, f"the knot kernels did not compile ({err}): the SX kernels"
    return lib, ""


def _build(cc, source, folder, lib):
    """Compile into a temporary file, then rename: a concurrent process never loads a
    half-written library."""
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        c = Path(tmp) / "kg_knot.c"
        c.write_text(source)
        out = Path(tmp) / lib.name
        subprocess.run([cc, *FLAGS, str(c), "-o", str(out), "-lm"], check=True, capture_output=True)
        os.replace(out, lib)
