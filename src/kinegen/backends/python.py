"""NumPy backend: one vectorized module per geometry."""

from sympy.printing.numpy import NumPyPrinter

from .common import base_context

NAME = "python"
TEMPLATES = {"kinematics.py.j2": "{name}_kinematics.py"}


class KinegenNumPyPrinter(NumPyPrinter):
    """NumPy printing with 17-digit floats and ``numpy.`` qualified calls."""

    def __init__(self):
        super().__init__({"fully_qualified_modules": True})


def context(desc):
    return base_context(desc, KinegenNumPyPrinter(), NAME)
