"""What every backend's context shares: kernels printed by a backend's printer."""

import sympy as sp

from ..plain.settings import SETTINGS
from ..status import LIMITS, STATUS


def print_kernel(kernel, printer):
    """A kernel as strings: inputs (name, size, symbol names), body, outputs."""
    return {
        "name": kernel.name,
        "tuple": "".join(part.capitalize() for part in kernel.name.split("_")),
        "doc": kernel.doc,
        "inputs": [
            {"name": p.name, "size": p.size, "doc": p.doc, "symbols": [str(s) for s in p.items]}
            for p in kernel.inputs
        ],
        "body": [(str(s), printer.doprint(e)) for s, e in kernel.body],
        "outputs": [
            {
                "name": p.name,
                "shape": list(p.shape),
                "size": p.size,
                "doc": p.doc,
                "exprs": [printer.doprint(sp.sympify(e)) for e in p.items],
            }
            for p in kernel.outputs
        ],
        "ops": kernel.op_count(),
    }


def used_kernels(desc, backend):
    """The kernels ``backend``'s solvers call, in the Description's order (by use)."""
    return [k for k in desc.kernels if backend in k.backends]


def base_context(desc, printer, backend):
    return {
        "name": desc.name,
        "geometry_sha256": desc.geometry_sha256,
        "kernels": [print_kernel(k, printer) for k in used_kernels(desc, backend)],
        "constants": desc.constants,
        "settings": SETTINGS.rendered(),
        "info": desc.info,
        "status": [{"name": n, "code": i, "doc": d} for i, (n, d) in enumerate(STATUS)],
        "limits": [{"name": n, "code": i, "doc": d} for i, (n, d) in enumerate(LIMITS)],
    }
