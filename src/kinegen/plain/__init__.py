"""Plain, geometry-independent solver source that the generated modules use.

Python: the generated NumPy module holds only what varies with the geometry (the derived
kernels and the constants); its solvers are these modules' functions, each taking that
module (``kin``) as its first argument, bound to it by ``bind``. C: the plain .c files
are inlined by the renderer so that the generated C stays a self-contained drop-in.
"""

import functools
import inspect
from pathlib import Path

HERE = Path(__file__).parent


class Kernels:
    """A live attribute view of a generated module's globals (its kernels and constants).

    The module object itself is not at hand while it executes (it is imported by path,
    not through sys.modules); its globals() dict is, and this view reads it at call time.
    """

    def __init__(self, namespace):
        self.__dict__ = namespace


def bind(kin, solver):
    """solver(kin, *args, **kwargs) as a function of the rest, with solver's name and doc."""

    @functools.wraps(solver)
    def bound(*args, **kwargs):
        return solver(kin, *args, **kwargs)

    signature = inspect.signature(solver)
    bound.__signature__ = signature.replace(parameters=list(signature.parameters.values())[1:])
    del bound.__wrapped__  # help() and inspect show the bound signature
    return bound


def c_source(name):
    """The text of plain/<name>.c, for the C templates to inline verbatim."""
    return (HERE / f"{name}.c").read_text().strip() + "\n"
