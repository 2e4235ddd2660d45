"""CasADi backend: a module that builds casadi.Function objects (SX), and those Functions
serialized as .casadi files that load with plain casadi (``casadi.Function.load``).

The kernels are printed with ``CasadiPrinter`` (SymPy's Python printer with casadi.sin,
casadi.atan2, ...), so every kernel body becomes an SX expression graph. The .casadi
files are made here, at render time, by executing the rendered module and serializing
its Functions: what is committed is exactly what the committed module builds.
``Function.serialize`` is deterministic for SX Functions (same graph, same text), so
the files are byte-reproducible and can live under generated/.
"""

import tempfile
import types
from pathlib import Path

from sympy.printing.pycode import PythonCodePrinter, _known_functions_math

from .common import base_context

NAME = "casadi"

# The Functions that are also saved as <name>_<function>.casadi (one template each,
# because a template renders exactly one file).
SAVED = (
    "ik",
    "fk",
    "bottom_ik",
    "top_ik",
    "bottom_fk",
    "top_fk",
    "constraints",
    "parasitic",
    "needle_tip",
    "jacobian",
)
MODULE_TEMPLATE = "kinematics.py.j2"
TEMPLATES = {MODULE_TEMPLATE: "{name}_casadi.py"}
TEMPLATES.update({f"{f}.casadi.j2": f"{{name}}_{f}.casadi" for f in SAVED})

# CasADi spells every function SymPy's math printer knows the same way, except these.
_RENAMED = {"ceiling": "ceil", "Sqrt": "sqrt", "loggamma": None, "factorial": None}


class CasadiPrinter(PythonCodePrinter):
    """SymPy expressions as casadi.* calls: the kernel bodies become SX expressions."""

    _kf = {
        k: f"casadi.{_RENAMED.get(k, v)}"
        for k, v in _known_functions_math.items()
        if _RENAMED.get(k, v) is not None
    }
    _kc = {"Pi": "casadi.pi", "E": "casadi.exp(1)"}

    def __init__(self):
        super().__init__({"fully_qualified_modules": True})

    def _print_Pow(self, expr, rational=False):
        return self._hprint_Pow(expr, rational=rational, sqrt="casadi.sqrt")

    def _print_Abs(self, expr):
        return f"casadi.fabs({self._print(expr.args[0])})"


def build_module(ctx, source="<kinegen casadi backend>"):
    """Render the module template with ``ctx`` and import the text as a module."""
    from ..render import environment

    header = {
        "template": f"templates/{NAME}/{MODULE_TEMPLATE}",
        "geometry": ctx["name"],
        "geometry_source": source,
        "geometry_sha256": ctx["geometry_sha256"],
        "inputs_sha256": "",
        "version": "",
    }
    text = environment(NAME).get_template(MODULE_TEMPLATE).render(**ctx, header=header)
    module = types.ModuleType(f"{ctx['name']}_casadi")
    exec(compile(text, module.__name__, "exec"), module.__dict__)
    return module


def context(desc):
    ctx = base_context(desc, CasadiPrinter(), NAME)
    ctx["saved"] = list(SAVED)
    functions = build_module(ctx).functions()
    ctx["serialized"] = {f: _saved_text(functions[f]) for f in SAVED}
    return ctx


def _saved_text(function):
    """What ``Function.save`` writes (ASCII; ``serialize()`` lacks the file's type tag)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{function.name()}.casadi"
        function.save(str(path))
        return path.read_text(encoding="ascii")


def check(folder, kin, rng, n):
    """CasADi against the NumPy module on n random reachable poses (``kinegen build``).

    folder: the geometry's generated folder (its casadi/ module is imported from there).
    Returns max relative differences; ``failed`` if any exceeds 1e-11.
    """
    import importlib.util

    import numpy as np

    folder = Path(folder)
    path = next((folder / NAME).glob("*_casadi.py"), None) or next(folder.glob("*_casadi.py"))
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    fns = module.functions()
    home = np.asarray(kin.HOME_POSE, dtype=float)
    pose = home + rng.uniform(-1, 1, (2 * n, 6)) * [80, 80, 0.4, 50, 0.35, 0.35]
    r = kin.ik(pose)
    pose, q = pose[r.status == 0][:n], r.value[r.status == 0][:n]
    seed = pose + rng.normal(0, 1, pose.shape) * [0.5, 0.5, 0.005, 0.5, 0.005, 0.005]

    def rel(a, b):
        return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))

    rows = {
        "rows": len(pose),
        "ik max rel diff": rel(module.batch(fns["ik"], pose)[0], q),
        "fk (Newton from a seed) max rel diff to the true pose": rel(
            module.batch(fns["fk"], q, seed)[0], pose
        ),
        "needle_tip max rel diff": rel(
            module.batch(fns["needle_tip"], pose)[0], kin.needle_tip(pose)
        ),
        "jacobian (J_twist) max rel diff": rel(
            module.batch(fns["jacobian"], q, pose)[1], kin.jacobian(q, pose)[1]
        ),
    }
    # the FK row may pick a neighbouring assembly mode near a type-II singularity: a
    # measured 1 in 10,000 with these seeds, so it is reported but not a failure
    bounded = [v for k, v in rows.items() if k.endswith("diff") and not k.startswith("fk")]
    rows["failed"] = max(bounded) > 1e-11
    return rows
