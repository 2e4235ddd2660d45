"""Compile a geometry's generated C and call it from Python (tests, checks, benchmarks).

    from kinegen import cbuild
    so = cbuild.compile_shared("generated/paper_table1/c", tmp_path)          # double
    c = cbuild.load(so, "paper_table1")
    q, status = c.ik(pose6)              # one row: numpy (6,), int status
    pose, status = c.fk(q6)              # working mode; c.fk(q6, previous=pose6): nearest
    out = c.batch("ik", poses)           # (n, 6) rows in one C loop: out.values, status, leg, limit

``compile_shared`` adds a small batch shim (a C loop per public function, written
here, not part of the generated code) so that 10,000 rows cost one ctypes call.
Functions a row cannot satisfy leave their outputs NaN (the C writes outputs only on
success). Without a C compiler ``find_compiler()`` is None and ``compile_shared``
raises ``CompilerMissing``.

Measured (default geometry, gcc 12 -O2, x86-64, 10,000 random rows; see
tests/test_c_backend.py and docs/c_backend.md): the double build agrees with the NumPy
backend to <= 1e-11 relative (|a - b| <= 1e-11 max(1, |b|)) for every function, with
identical status codes.
"""

import ctypes
import os
import shutil
import subprocess
from pathlib import Path
from typing import NamedTuple

import numpy as np

WARN = (
    "-std=c99",
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Werror",
    "-Wshadow",
    "-Wconversion",
)

# Public functions: inputs [(size, nullable)], outputs [(kind, size)], has a fail struct.
# kind "r": kg_real values, "i": one int; "M" in a size is the number of bottom modes.
SPECS = {
    "bottom_ik": ([(3, False)], [("r", "3")], True),
    "bottom_fk_all": ([(3, False)], [("r", "M*3"), ("i", "1")], True),
    "bottom_fk": ([(3, False)], [("r", "3")], True),
    "bottom_fk_nearest": ([(3, False), (3, False)], [("r", "3")], True),
    "top_ik": ([(3, False)], [("r", "3")], True),
    "top_ik_full": ([(3, False)], [("r", "6")], True),
    "top_fk_joints": ([(3, False), (3, True)], [("r", "3"), ("i", "1")], True),
    "top_fk": ([(3, False)], [("r", "3")], True),
    "top_fk_nearest": ([(3, False), (3, False)], [("r", "3")], True),
    "top_fk6": ([(3, False), (3, True)], [("r", "6")], True),
    "parasitic": ([(3, False)], [("r", "3")], False),
    "ik": ([(6, False)], [("r", "6")], True),
    "fk": ([(6, False)], [("r", "6")], True),
    "fk_nearest": ([(6, False), (6, False)], [("r", "6")], True),
    "transform": ([(6, False)], [("r", "16")], False),
    "needle_tip": ([(6, False)], [("r", "3")], False),
    "jacobian": ([(6, False), (6, False)], [("r", "36"), ("r", "36"), ("r", "4")], True),
    "singularity": ([(6, False), (6, False)], [("r", "4")], False),
}


class CompilerMissing(RuntimeError):
    """No C compiler on this machine."""


class Batch(NamedTuple):
    values: tuple  # one array (n, size) per output
    status: np.ndarray
    leg: np.ndarray
    limit: np.ndarray


def find_compiler(prefer=None):
    """$CC, then cc, gcc, clang: the first that exists, else None."""
    for name in [prefer, os.environ.get("CC"), "cc", "gcc", "clang"]:
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def geometry_name(c_folder):
    """The geometry a generated C folder belongs to (from its header's file name)."""
    headers = sorted(Path(c_folder).glob("*_kinematics.h"))
    if len(headers) != 1:
        raise FileNotFoundError(f"{c_folder}: expected one *_kinematics.h, found {len(headers)}")
    return headers[0].name[: -len("_kinematics.h")]


def shim_source(prefix):
    """C batch loops over every public function (one ctypes call for n rows)."""
    lines = [f'#include "{prefix}_kinematics.h"', f"#define M {prefix.upper()}_BOTTOM_MODES", ""]
    lines += ["int kgshim_modes(void);", "int kgshim_modes(void)", "{", "    return M;", "}", ""]
    for name, (inputs, outputs, has_fail) in SPECS.items():
        params = ["int n"]
        params += [f"const kg_real *in{k}" for k in range(len(inputs))]
        params += [
            f"{'kg_real' if kind == 'r' else 'int'} *out{k}" for k, (kind, _) in enumerate(outputs)
        ]
        params += ["int *status", "int *leg", "int *limit"]
        args = []
        for k, (size, nullable) in enumerate(inputs):
            row = f"in{k} + {size} * i"
            args.append(f"(in{k} != 0 ? {row} : 0)" if nullable else row)
        for k, (_, size) in enumerate(outputs):
            row = f"out{k} + ({size}) * i"
            args.append(f"(kg_real (*)[3])({row})" if name == "bottom_fk_all" and k == 0 else row)
        if has_fail:
            args.append("&f")
        lines += [
            f"int kgshim_{name}({', '.join(params)});",
            f"int kgshim_{name}({', '.join(params)})",
            "{",
            "    int i;",
            "    for (i = 0; i < n; ++i) {",
            f"        {prefix}_fail f = {{0, 0}};",
            f"        status[i] = {prefix}_{name}({', '.join(args)});",
            "        leg[i] = f.leg;",
            "        limit[i] = f.limit;",
            "    }",
            "    return 0;",
            "}",
            "",
        ]
    return "\n".join(lines)


def compile_shared(c_folder, out_dir, real="double", extra_flags=(), cc=None, opt="-O2"):
    """Build a shared library of the generated C in ``c_folder`` (plus the batch shim).

    real: "double" or "float" (-DKG_USE_FLOAT -Wdouble-promotion). Compiles with the
    project's warning flags and -Werror, so a warning fails the build. Returns the .so.
    """
    if real not in ("double", "float"):
        raise ValueError(f"real must be 'double' or 'float', not {real!r}")
    compiler = find_compiler(cc)
    if compiler is None:
        raise CompilerMissing("no C compiler found ($CC, cc, gcc, clang)")
    c_folder, out_dir = Path(c_folder).resolve(), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    prefix = geometry_name(c_folder)
    shim = out_dir / f"{prefix}_shim_{real}.c"
    shim.write_text(shim_source(prefix))
    lib = out_dir / f"lib{prefix}_{real}.so"
    flags = list(WARN) + ([opt] if opt else [])
    if real == "float":
        flags += ["-DKG_USE_FLOAT", "-Wdouble-promotion"]
    cmd = [compiler, *flags, *extra_flags, "-fPIC", "-shared", f"-I{c_folder}"]
    cmd += [str(c_folder / f"{prefix}_kinematics.c"), str(shim), "-o", str(lib), "-lm"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"C build failed:\n{' '.join(cmd)}\n{res.stderr}")
    return lib


class CKinematics:
    """Python callables over one compiled library: ``batch`` for many rows, and one-row
    wrappers ``ik``, ``fk``, ``call``."""

    def __init__(self, path, geometry_name):
        self.path = Path(path)
        self.name = geometry_name
        self.lib = ctypes.CDLL(str(self.path))
        size = getattr(self.lib, f"{geometry_name}_real_size")
        size.restype = ctypes.c_int
        self.dtype = np.float32 if size() == 4 else np.float64
        self.real = "float" if self.dtype == np.float32 else "double"
        self.lib.kgshim_modes.restype = ctypes.c_int
        self.modes = self.lib.kgshim_modes()
        self._fns = {}
        ptr = ctypes.POINTER(ctypes.c_double if self.real == "double" else ctypes.c_float)
        iptr = ctypes.POINTER(ctypes.c_int)
        for name, (inputs, outputs, _) in SPECS.items():
            fn = getattr(self.lib, f"kgshim_{name}")
            fn.argtypes = [ctypes.c_int] + [ptr] * len(inputs)
            fn.argtypes += [ptr if kind == "r" else iptr for kind, _ in outputs] + [iptr] * 3
            fn.restype = ctypes.c_int
            self._fns[name] = fn

    def _size(self, size):
        if size.startswith("M*"):
            return self.modes * int(size[2:])
        return int(size)

    def batch(self, name, *inputs):
        """Run function ``name`` on n rows: inputs (n, size) arrays (None for a
        nullable input). Returns Batch(values, status, leg, limit) as float64/int arrays;
        outputs of failed rows are NaN (int outputs -1)."""
        spec_in, spec_out, _ = SPECS[name]
        if len(inputs) != len(spec_in):
            raise TypeError(f"{name} takes {len(spec_in)} inputs, got {len(inputs)}")
        arrays, n = [], None
        for x, (size, nullable) in zip(inputs, spec_in, strict=True):
            if x is None:
                if not nullable:
                    raise TypeError(f"{name}: this input cannot be None")
                arrays.append(None)
                continue
            a = np.ascontiguousarray(np.atleast_2d(x), dtype=self.dtype)
            if a.shape[-1] != size:
                raise ValueError(f"{name}: input rows must have {size} values, got {a.shape}")
            a = a.reshape(-1, size)
            n = a.shape[0] if n is None else n
            if a.shape[0] != n:
                raise ValueError(f"{name}: inputs have different row counts")
            arrays.append(a)
        outs = []
        for kind, size in spec_out:
            width = self._size(size)
            if kind == "r":
                outs.append(np.full((n, width), np.nan, dtype=self.dtype))
            else:
                outs.append(np.full((n, width), -1, dtype=np.intc))
        status, leg, limit = (np.full(n, -1, dtype=np.intc) for _ in range(3))
        args = [n] + [None if a is None else _pointer(a) for a in arrays]
        args += [_pointer(o) for o in outs] + [_pointer(status), _pointer(leg), _pointer(limit)]
        self._fns[name](*args)
        values = tuple(o.astype(np.float64) if o.dtype != np.intc else o for o in outs)
        return Batch(values, status.astype(int), leg.astype(int), limit.astype(int))

    def call(self, name, *inputs):
        """One row: (outputs..., status, fail_leg, fail_limit) with outputs 1-D arrays."""
        inputs = [None if x is None else np.asarray(x, dtype=float)[None] for x in inputs]
        b = self.batch(name, *inputs)
        return (*[v[0] for v in b.values], int(b.status[0]), int(b.leg[0]), int(b.limit[0]))

    def ik(self, pose6):
        """(q (6,), status) of one pose."""
        q, status, _, _ = self.call("ik", pose6)
        return q, status

    def fk(self, q6, previous=None):
        """(pose (6,), status): working mode, or nearest ``previous`` (6,)."""
        if previous is None:
            pose, status, _, _ = self.call("fk", q6)
        else:
            pose, status, _, _ = self.call("fk_nearest", q6, previous)
        return pose, status


def _pointer(a):
    ctype = {np.dtype(np.float64): ctypes.c_double, np.dtype(np.float32): ctypes.c_float}
    ctype[np.dtype(np.intc)] = ctypes.c_int
    return a.ctypes.data_as(ctypes.POINTER(ctype[a.dtype]))


def load(path, geometry_name):
    """Load a library built by ``compile_shared`` for ``geometry_name``."""
    return CKinematics(path, geometry_name)
