"""Build the generated C and call it from Python (tests, checks, benchmarks): one module a job.

    from kinegen import cbuild
    so = cbuild.compile_shared("generated/paper_table1/c", tmp_path)          # double
    c = cbuild.load(so, "paper_table1")
    q, status = c.ik(pose6)              # one row: numpy (6,), int status
    out = c.batch("ik", poses)           # (n, 6) rows in one C loop

The jobs: ccompile (the compiler, warning flags and the batch shim), cwrap (the ctypes
wrapper and the public functions' ports), ccompare (the comparison with NumPy that
``kinegen build`` and the tests run) and m4report (the Cortex-M4 code size and stack).
This module gathers their names for the callers.
"""

from .ccompare import (
    PERTURBATION,
    POSE_HIGH,
    POSE_LOW,
    SEARCHES,
    TOP_MODES_TOL,
    _compare_all_modes,
    _wrapped_gap,
    check,
    compare,
    compare_top_modes,
    normwise_error,
    random_inputs,
    reference,
    rel_error,
)
from .ccompile import (
    WARN,
    CompilerMissing,
    compile_shared,
    find_compiler,
    geometry_name,
    shim_source,
)
from .cwrap import SPECS, Batch, CKinematics, load
from .m4report import ARM_FLAGS, cortex_m4_report

__all__ = [
    "ARM_FLAGS",
    "PERTURBATION",
    "POSE_HIGH",
    "POSE_LOW",
    "SEARCHES",
    "SPECS",
    "TOP_MODES_TOL",
    "WARN",
    "Batch",
    "CKinematics",
    "CompilerMissing",
    "_compare_all_modes",
    "_wrapped_gap",
    "check",
    "compare",
    "compare_top_modes",
    "compile_shared",
    "cortex_m4_report",
    "find_compiler",
    "geometry_name",
    "load",
    "normwise_error",
    "random_inputs",
    "reference",
    "rel_error",
    "shim_source",
]
