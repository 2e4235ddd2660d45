"""Python callables over a compiled library of the generated C (ctypes).

    c = cwrap.load(so, "paper_table1")   # so: ccompile.compile_shared(...)
    q, status = c.ik(pose6)              # one row: numpy (6,), int status
    pose, status = c.fk(q6)              # working mode; c.fk(q6, previous=pose6): nearest
    out = c.batch("ik", poses)           # (n, 6) rows in one C loop: out.values, status, leg, limit

Functions a row cannot satisfy leave their outputs NaN (the C writes outputs only on
success). SPECS (from kinegen.capi, the C API's table) lists every public function's
ports, for the wrapper and the shim.
"""

import ctypes
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import capi

# Public functions (kinegen.capi, the C API's table): inputs [(size, nullable)],
# outputs [(kind, size)], has a fail struct. kind "r": kg_real values, "i": one int;
# "M" in a size is the number of bottom modes, "T" the number of top modes.
SPECS = capi.specs()


class Batch(NamedTuple):
    values: tuple  # one array (n, size) per output
    status: np.ndarray
    leg: np.ndarray
    limit: np.ndarray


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
        self.lib.kgshim_top_modes.restype = ctypes.c_int
        self.top_modes = self.lib.kgshim_top_modes()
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
        if size.startswith("T*"):
            return self.top_modes * int(size[2:])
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
            with np.errstate(over="ignore"):  # 1e308 -> inf in a float build: intended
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
