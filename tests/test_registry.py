"""The kernel registry (derivation/description.py's KERNEL_BACKENDS) against the code.

Each backend emits only the kernels its solvers call: a kernel listed for a backend that
never calls it would be dead code in the generated files (an unused static function fails
-Werror in C), one called but not listed would be missing. The calls are read from the
plain solver sources and the C templates, not from the registry.
"""

import inspect
import re

import numpy as np

from kinegen import paths
from kinegen.derivation.description import KERNEL_BACKENDS

PLAIN = paths.REPO / "src" / "kinegen" / "plain"


def _called(text, pattern):
    return {k for k in KERNEL_BACKENDS if re.search(pattern.format(re.escape(k)), text)}


def _listed(backend):
    return {k for k, users in KERNEL_BACKENDS.items() if backend in users}


def test_numpy_kernels_are_the_ones_the_plain_solvers_call():
    text = "".join(p.read_text() for p in sorted(PLAIN.glob("*.py")) if p.name != "casadi_model.py")
    assert _called(text, r"\bkin\.{}\(") == _listed("python")


def test_casadi_kernels_are_the_ones_its_expressions_call():
    text = (PLAIN / "casadi_model.py").read_text()
    assert _called(text, r"\bkin\.{}\(") == _listed("casadi")


def test_c_kernels_are_the_ones_the_c_solvers_call():
    sources = [*sorted((paths.TEMPLATES / "c").rglob("*.j2")), *sorted(PLAIN.glob("*.c"))]
    text = "".join(p.read_text() for p in sources)
    assert _called(text, r"(?:_k_|KG_P\(k_){}\)?\(") == _listed("c")  # KG_P(k_name)(


def test_generated_modules_define_exactly_the_listed_kernels(robot):
    own = {
        name
        for name, v in vars(robot.kin).items()
        if inspect.isfunction(v) and v.__module__ == robot.kin.__name__
    }
    assert own - {"_stack"} == _listed("python")


def test_kernel_outputs_are_named_as_their_ports(robot):
    """Each NumPy kernel returns a NamedTuple of its ports, in the order its doc lists."""
    kin = robot.kin
    for name in _listed("python"):
        kernel = getattr(kin, name)
        listed = re.search(r"Returns (.*?)\.\n", kernel.__doc__, re.S).group(1)
        ports = re.findall(r"(\w+) \(\.\.\.", listed)
        sizes = [int(n) for n in re.findall(r"^    \w+: \(\.\.\., (\d+)\)", kernel.__doc__, re.M)]
        with np.errstate(all="ignore"):  # only the names matter here
            out = kernel(*[np.full(n, 0.1) for n in sizes])
        assert type(out)._fields == tuple(ports), name


def test_plain_solvers_read_kernel_outputs_by_name():
    """No kin.<kernel>(...)[i]: a reordered port would silently change such a read."""
    for p in sorted(PLAIN.glob("*.py")):
        for k in KERNEL_BACKENDS:
            assert not re.search(rf"\bkin\.{k}\([^()]*(\([^()]*\)[^()]*)*\)\[", p.read_text()), (
                p.name,
                k,
            )
