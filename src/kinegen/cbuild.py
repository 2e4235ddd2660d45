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

Measured (default geometry, gcc 12 -O2, x86-64, 10,000 random rows; tests/test_c_backend.py,
docs/c_backend.md): the double build agrees with the NumPy backend to <= 1e-11 (normwise
per row) for every function, with identical status/leg/limit except on ill-posed rows and
on top-FK searches from arbitrary actuators; the float build to 2e-6 (IK), 1.1e-5 (top
FK), 2.2e-4 (bottom FK, near-singular rows), 1.2e-4 (Jacobian).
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
# kind "r": kg_real values, "i": one int; "M" in a size is the number of bottom modes,
# "T" the number of top modes.
SPECS = {
    "bottom_ik": ([(3, False)], [("r", "3")], True),
    "bottom_fk_all": ([(3, False)], [("r", "M*3"), ("i", "1")], True),
    "bottom_fk": ([(3, False)], [("r", "3")], True),
    "bottom_fk_nearest": ([(3, False), (3, False)], [("r", "3")], True),
    "top_ik": ([(3, False)], [("r", "3")], True),
    "top_ik_full": ([(3, False)], [("r", "6")], True),
    "top_fk_joints": ([(3, False), (3, True)], [("r", "3"), ("i", "1")], True),
    "top_fk_all": (
        [(3, False)],
        [("r", "T*3"), ("r", "T*3"), ("r", "T*1"), ("i", "1")],
        True,
    ),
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
    lines = [f'#include "{prefix}_kinematics.h"', f"#define M {prefix.upper()}_BOTTOM_MODES"]
    lines += [f"#define T {prefix.upper()}_TOP_MODES", ""]
    lines += ["int kgshim_modes(void);", "int kgshim_modes(void)", "{", "    return M;", "}", ""]
    lines += ["int kgshim_top_modes(void);", "int kgshim_top_modes(void)", "{", "    return T;"]
    lines += ["}", ""]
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
            modes3 = size.endswith("*3") and size[0] in "MT"  # kg_real poses[modes][3]
            args.append(f"(kg_real (*)[3])({row})" if modes3 else row)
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


# ---------------------------------------------------------------- comparison with NumPy
POSE_LOW = np.array([-120.0, -120.0, -0.5, -70.0, -0.45, -0.45])  # around home
POSE_HIGH = np.array([120.0, 120.0, 0.5, 70.0, 0.45, 0.45])


def random_inputs(kin, rng, n):
    """Rows to compare on: poses in a box around home (some out of reach), actuators
    (half the IK of those poses, half uniform over and beyond the limits) and
    previous poses (the true pose nudged, or random where there is none)."""
    home = np.asarray(kin.HOME_POSE, dtype=float)
    pose = home + rng.uniform(POSE_LOW, POSE_HIGH, (n, 6))
    r = kin.ik(pose)
    q = np.empty((n, 6))
    lo = np.r_[kin.STROKE_MIN * 1.05, [kin.THETA_MIN - 0.05] * 3]
    hi = np.r_[kin.STROKE_MAX * 1.05, [kin.THETA_MAX + 0.05] * 3]
    q[:] = rng.uniform(lo, hi, (n, 6))
    use = (r.status == 0) & (np.arange(n) % 2 == 0)
    q[use] = r.value[use]
    prev = home + rng.uniform(POSE_LOW, POSE_HIGH, (n, 6))
    prev[use] = pose[use] + rng.normal(0.0, [2.0, 2.0, 0.02, 2.0, 0.02, 0.02], (use.sum(), 6))
    return {"pose": pose, "q": q, "previous": prev, "q_of_pose": np.where(use[:, None], q, np.nan)}


def rel_error(a, b):
    """Componentwise: max |a - b| / max(1, |b|) over the entries (0 for no entries)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


def normwise_error(a, b):
    """Normwise per row: max over rows of |a - b|_inf / max(1, |b|_inf) (Higham's
    normwise relative error; a small entry computed from large ones, such as q_y of
    0.5 mm from 200 mm links, is judged at the scale of the row)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.size == 0:
        return 0.0
    a, b = a.reshape(a.shape[0], -1), b.reshape(b.shape[0], -1)
    num = np.abs(a - b).max(-1)
    return float(np.max(num / np.maximum(1.0, np.abs(b).max(-1))))


def _numpy_cases(kin, x):
    """name -> (C inputs, NumPy function of those inputs -> (values, status, leg, limit))."""
    pose, q, prev = x["pose"], x["q"], x["previous"]
    qp = np.where(np.isfinite(x["q_of_pose"]), x["q_of_pose"], kin.HOME_ACTUATORS)
    pp = np.where(np.isfinite(x["q_of_pose"]), pose, kin.HOME_POSE)

    def res(f):
        def run(*a):
            r = f(*a)
            return (r.value,), r.status, r.leg, r.limit

        return run

    def plain(f):
        def run(*a):
            values = f(*a)
            values = values if isinstance(values, tuple) else (values,)
            n = a[0].shape[0]
            zeros = np.zeros(n, dtype=int)
            return tuple(np.asarray(v).reshape(n, -1) for v in values), zeros, zeros, zeros

        return run

    def joints(theta1, seed):
        r = kin.top_fk_joints(theta1, seed)
        return (r[1],), *r[2:]

    def top6(theta1, previous=None):
        r = kin.top_fk6(theta1, previous)
        return (r.value,), r.status, r.leg, r.limit

    return {
        "bottom_ik": ((pose[:, :3],), res(kin.bottom_ik)),
        "bottom_fk": ((q[:, :3],), res(kin.bottom_fk)),
        "bottom_fk_nearest": ((q[:, :3], prev[:, :3]), res(kin.bottom_fk)),
        "top_ik": ((pose[:, 3:],), res(kin.top_ik)),
        "top_ik_full": ((pose[:, 3:],), res(kin.top_ik_full)),
        "top_fk_joints": ((q[:, 3:], None), joints),
        "top_fk": ((q[:, 3:],), res(kin.top_fk)),
        "top_fk_nearest": ((q[:, 3:], prev[:, 3:]), res(kin.top_fk)),
        "top_fk6": ((q[:, 3:], None), top6),
        "parasitic": ((pose[:, 3:],), plain(kin.parasitic)),
        "ik": ((pose,), res(kin.ik)),
        "fk": ((q,), res(kin.fk)),
        "fk_nearest": ((q, prev), res(kin.fk)),
        "transform": ((pose,), plain(kin.transform)),
        "needle_tip": ((pose,), plain(kin.needle_tip)),
        "jacobian": ((qp, pp), plain(kin.jacobian)),
        "singularity": ((qp, pp), plain(lambda a, b: kin.jacobian(a, b)[2])),
    }


PERTURBATION = 1e-12  # relative; rows whose NumPy answer changes under it are ill-posed

# Newton from an estimate without a seed near the answer (top_fk_joints) is a search
# (an estimate, then a continuation whose stages may wander): on arbitrary actuator sets
# two backends that round differently can end in different places. It is compared
# strictly only on actuators that are the IK of a pose. Every other top FK solves
# globally (all real modes, then a rule), as NumPy does.
SEARCHES = {"top_fk_joints"}


def _sensitive(fn, inputs, ref, rng, tries=1):
    """Rows where NumPy's own status or values change when the inputs move by
    PERTURBATION (relative): Newton wandering on an unreachable input, a root pair about
    to merge. No backend can be asked to agree with another there."""
    values, status, leg, limit = ref
    n = status.shape[0]
    flag = np.zeros(n, dtype=bool)
    for _ in range(tries):
        moved = [
            None if a is None else a * (1.0 + PERTURBATION * rng.standard_normal(a.shape))
            for a in inputs
        ]
        v2, s2, l2, m2 = fn(*moved)
        flag |= (s2 != status) | (l2 != leg) | (m2 != limit)
        ok = (s2 == 0) & (status == 0)
        for a, b in zip(values, v2, strict=True):
            a, b = np.asarray(a, float).reshape(n, -1), np.asarray(b, float).reshape(n, -1)
            err = np.abs(a - b) / np.maximum(1.0, np.abs(a))
            flag |= ok & (np.nan_to_num(err, nan=1.0).max(-1) > 1e-6)
    return flag


def reference(kin, rng, n, sensitivity=True):
    """NumPy's answers on n random rows, computed once for several C builds:
    {"inputs": random_inputs(...), "cases": {name: (C inputs, (values, status, leg,
    limit), ill-posed rows)}}."""
    x = random_inputs(kin, rng, n)
    cases = {}
    for name, (inputs, fn) in _numpy_cases(kin, x).items():
        ref = fn(*inputs)
        ill = _sensitive(fn, inputs, ref, rng) if sensitivity else np.zeros(n, dtype=bool)
        cases[name] = (inputs, ref, ill)
    return {"inputs": x, "cases": cases}


def compare(c, kin, rng, n, ref=None):
    """Run every public C function and its NumPy counterpart on n random rows.

    Returns {function: counts} with, over the rows that are not ill-posed
    (``_sensitive``, counted in "ill_posed"): "max_rel" (rel_error where both solved;
    for the SEARCHES only on actuators that are the IK of a pose), "max_normwise"
    (normwise_error over the same rows), "status_mismatch"
    (rows whose (status, leg, limit) differ), "mismatch_from_ik" (the same on
    actuators that are the IK of a pose), "c_only" / "numpy_only" (rows only one
    backend solved), "ok_rows". "bottom_fk_all" compares the sets of real modes.
    """
    ref = ref if ref is not None else reference(kin, rng, n)
    from_ik = np.isfinite(ref["inputs"]["q_of_pose"]).all(-1)
    report = {}
    for name, (inputs, (values, status, leg, limit), ill) in ref["cases"].items():
        n = status.shape[0]
        b = c.batch(name, *inputs)
        same = (b.status == status) & (b.leg == leg) & (b.limit == limit)
        ok = (b.status == 0) & (status == 0) & ~ill
        judged = ok & from_ik if name in SEARCHES else ok
        real_out = [v for v in b.values if v.dtype != np.intc]
        pairs = [
            (cv[judged], np.asarray(nv).reshape(n, -1)[judged])
            for cv, nv in zip(real_out, values, strict=True)
        ]
        report[name] = {
            "max_rel": max(rel_error(*p) for p in pairs),
            "max_normwise": max(normwise_error(*p) for p in pairs),
            "status_mismatch": int((~same & ~ill).sum()),
            "mismatch_from_ik": int((~same & ~ill & from_ik).sum()),
            "c_only": int(((b.status == 0) & (status != 0) & ~ill).sum()),
            "numpy_only": int(((b.status != 0) & (status == 0) & ~ill).sum()),
            "ok_rows": int(ok.sum()),
            "ill_posed": int(ill.sum()),
        }
    report["bottom_fk_all"] = _compare_all_modes(c, kin, ref["inputs"]["q"][:, :3])
    report["top_fk_all"] = compare_top_modes(c, kin, ref["inputs"]["q"][:, 3:])
    return report


def _compare_all_modes(c, kin, d):
    """Every real mode: same count per row, each C mode next to one NumPy mode."""
    b = c.batch("bottom_fk_all", d)
    poses, valid, status = kin.bottom_fk_all(d)
    n = d.shape[0]
    count = valid.sum(-1)
    ok = (b.status == 0) & (status == 0)
    mismatch = int(((b.status != 0) != (status != 0)).sum())
    mismatch += int((ok & (b.values[1][:, 0] != count)).sum())
    worst = worst_norm = 0.0
    cp = b.values[0].reshape(n, -1, 3)
    for i in np.flatnonzero(ok & (b.values[1][:, 0] == count)):
        ref = poses[i][valid[i]]
        for p in cp[i, : b.values[1][i, 0]]:
            j = int(np.argmin([rel_error(p, r) for r in ref]))
            worst = max(worst, rel_error(p, ref[j]))
            worst_norm = max(worst_norm, normwise_error(p[None], ref[j][None]))
    return {
        "max_rel": worst,
        "max_normwise": worst_norm,
        "status_mismatch": mismatch,
        "ok_rows": int(ok.sum()),
    }


def _wrapped_gap(a, b):
    """For each row of a (n, 3): the max-norm wrapped distance to the nearest row of b."""
    if len(b) == 0:
        return np.full(len(a), np.inf)
    d = np.abs((a[:, None] - b[None] + np.pi) % (2 * np.pi) - np.pi).max(-1)
    return d.min(-1)


TOP_MODES_TOL = 1e-7  # rad: a C mode and a NumPy mode this close are one mode


def compare_top_modes(c, kin, theta1, tol=TOP_MODES_TOL):
    """C top_fk_all against NumPy's top_fk_modes, as sets of passive angles.

    Counts rows whose status differs ("status_mismatch") or whose mode count differs
    ("count_mismatch"), C modes with no NumPy mode within tol (rad, wrapped; "c_extra")
    and NumPy modes with no C mode ("c_missing"). A C mode NumPy lacks that closes the
    loop closures D_ij to TOP_RESIDUAL_TOL in NumPy's own kernel is a mode NumPy missed
    ("numpy_missed", its row not a count mismatch), not a C error. "max_normwise": the
    worst pose error of matched modes."""
    b = c.batch("top_fk_all", theta1)
    m = kin.top_fk_modes(theta1)
    n = theta1.shape[0]
    ok = (b.status == 0) & (m.status == 0)
    c_count = b.values[3][:, 0]
    out = {"status_mismatch": int((b.status != m.status).sum()), "ok_rows": int(ok.sum())}
    counts = {"count_mismatch": 0, "c_extra": 0, "c_missing": 0, "numpy_missed": 0}
    worst = worst_pose = 0.0
    ct2 = b.values[1].reshape(n, -1, 3)
    cp = b.values[0].reshape(n, -1, 3)
    for i in np.flatnonzero(ok):
        mine, theirs = ct2[i, : c_count[i]], m.theta2[i][m.valid[i]]
        g1, g2 = _wrapped_gap(mine, theirs), _wrapped_gap(theirs, mine)
        extra = g1 > tol
        if extra.any():
            th1 = np.broadcast_to(theta1[i], mine[extra].shape)
            closes = np.abs(kin.top_constraints(th1, mine[extra])[0]).max(-1)
            true = closes <= kin.TOP_RESIDUAL_TOL
            counts["numpy_missed"] += int(true.sum())
            counts["c_extra"] += int((~true).sum())
            extra[extra] = ~true
        counts["c_missing"] += int((g2 > tol).sum())
        missed = int((g1 > tol).sum()) - int(extra.sum())
        counts["count_mismatch"] += int(c_count[i] - missed != len(theirs))
        worst = max(worst, float(g1[~(g1 > tol)].max(initial=0.0)))
        for p, t in zip(cp[i, : c_count[i]][g1 <= tol], mine[g1 <= tol], strict=True):
            j = int(np.argmin(_wrapped_gap(theirs, t[None])))
            worst_pose = max(worst_pose, normwise_error(p[None], m.poses[i][m.valid[i]][j][None]))
    out.update(counts, max_gap=worst, max_normwise=worst_pose, max_rel=worst_pose)
    return out


def check(folder, kin, rng, n):
    """``kinegen build``'s C check: compile (double) and compare every function with
    NumPy on n random rows; "failed" when an error exceeds 1e-11 (normwise) or a
    status differs where the answer is well posed (see ``compare``)."""
    import tempfile

    folder = Path(folder)
    folder = folder / "c" if (folder / "c").is_dir() else folder
    if find_compiler() is None:
        return {"skipped": "no C compiler"}
    with tempfile.TemporaryDirectory(prefix="kinegen-c-") as tmp:
        c = load(compile_shared(folder, tmp), geometry_name(folder))
        report = compare(c, kin, rng, n)
    out, failed = {}, False
    for name, r in report.items():
        mismatches = r.get("mismatch_from_ik", 0) if name in SEARCHES else r["status_mismatch"]
        out[f"{name}: max error (normwise)"] = r["max_normwise"]
        out[f"{name}: status mismatches"] = mismatches
        limit = 1e-11
        if name == "top_fk_all":  # the sets of modes
            mismatches += r["count_mismatch"] + r["c_extra"] + r["c_missing"]
            out[f"{name}: status mismatches"] = mismatches
            # every mode, those in a tight root cluster too (conditioned to ~1e-9 there,
            # 2e-9 seen): matched to TOP_MODES_TOL rad, their poses agree to the same
            limit = TOP_MODES_TOL
        failed |= r["max_normwise"] > limit or mismatches > 0
    out["failed"] = failed
    return out


# ---------------------------------------------------------------- firmware report
ARM_FLAGS = (
    "-mcpu=cortex-m4",
    "-mthumb",
    "-mfloat-abi=hard",
    "-mfpu=fpv4-sp-d16",
    "-Os",
    "-ffunction-sections",
    "-fstack-usage",
    "-fcallgraph-info=su",
    "-DKG_USE_FLOAT",
    "-Wdouble-promotion",
)


def cortex_m4_report(c_folder, out_dir, cc="arm-none-eabi-gcc"):
    """Cross-compile the generated C for Cortex-M4F (float) with the warning flags and
    report per function: .text bytes, its own stack frame, its worst stack (the
    deepest call chain through the call graph gcc writes with -fcallgraph-info; libm
    calls count 0) and the .text of everything it calls (libm not included).
    Returns {"functions": {name: (text, frame, worst, text_with_callees)}, "text_total",
    "undefined": symbols the object needs (a double-precision helper here would mean
    a silent promotion)}."""
    if shutil.which(cc) is None:
        raise CompilerMissing(f"{cc} not found")
    c_folder, out_dir = Path(c_folder).resolve(), Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    prefix = geometry_name(c_folder)
    obj = out_dir / f"{prefix}_kinematics.o"
    cmd = [cc, *WARN, *ARM_FLAGS, "-c", str(c_folder / f"{prefix}_kinematics.c"), "-o", str(obj)]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=out_dir)
    if res.returncode != 0:
        raise RuntimeError(f"Cortex-M4 build failed:\n{' '.join(cmd)}\n{res.stderr}")
    nm = shutil.which(cc.replace("gcc", "nm")) or "nm"
    sizes = {}
    for line in subprocess.run(
        [nm, "-S", str(obj)], capture_output=True, text=True
    ).stdout.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "Tt":
            sizes[parts[3]] = int(parts[1], 16)
    undefined = subprocess.run([nm, "-u", str(obj)], capture_output=True, text=True).stdout.split()
    undefined = [u for u in undefined if u != "U"]
    frames, calls = _callgraph(obj.with_suffix(".ci"))
    worst = {}

    def depth(f, seen=()):
        if f in worst:
            return worst[f]
        if f in seen:  # recursion would make the stack unbounded: none is generated
            raise RuntimeError(f"recursion through {f}")
        w = frames.get(f, 0) + max((depth(g, seen + (f,)) for g in calls.get(f, ())), default=0)
        worst[f] = w
        return w

    def reachable(f):
        seen, todo = set(), [f]
        while todo:
            g = todo.pop()
            if g not in seen:
                seen.add(g)
                todo.extend(calls.get(g, ()))
        return seen

    functions = {}
    for f in sorted(set(sizes) | set(frames)):  # gcc clones appear as f.constprop.0
        code = sum(sizes.get(g, 0) for g in reachable(f))
        functions[f] = (sizes.get(f, 0), frames.get(f, 0), depth(f), code)
    return {"functions": functions, "text_total": sum(sizes.values()), "undefined": undefined}


def _callgraph(ci):
    """(frame bytes per function, callees per function) from gcc's .ci (VCG) file."""
    import re

    frames, calls = {}, {}
    node = re.compile(r'node: \{ title: "(?:[^"]*:)?([^":]+)" label: "[^"]*\\n(\d+) bytes')
    edge = re.compile(
        r'edge: \{ sourcename: "(?:[^"]*:)?([^":]+)" targetname: "(?:[^"]*:)?([^":]+)"'
    )
    for line in Path(ci).read_text().splitlines():
        m = node.match(line)
        if m:
            frames[m.group(1)] = int(m.group(2))
            continue
        m = edge.match(line)
        if m:
            calls.setdefault(m.group(1), set()).add(m.group(2))
    return frames, calls
