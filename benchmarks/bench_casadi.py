"""Evaluation time of the CasADi Functions (SX virtual machine), CasADi's own C
(Function.generate, gcc -O2) and our generated C, with NumPy as the reference.

    python benchmarks/bench_casadi.py [rows]

Each path evaluates 10,000 rows in one call (Function.map for CasADi, the batch shim
for our C, vectorized NumPy); the table gives microseconds per row (best of 5) and the
largest relative difference from NumPy. FK: CasADi runs its unrolled Newton from a
seed 0.5 mm / 0.005 rad off; NumPy and our C solve the polynomial and pick the root
nearest that seed.
"""

import importlib.util
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi
import numpy as np

from kinegen import cbuild, paths
from kinegen.robot import Robot

FOLDER = paths.GENERATED / "paper_table1"
NAMES = ("ik", "fk", "needle_tip", "jacobian")


def best(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def rel(a, b):
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


def casadi_module():
    path = FOLDER / "casadi" / "paper_table1_casadi.py"
    spec = importlib.util.spec_from_file_location("kg_casadi", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def casadi_c(fns, tmp):
    gen = casadi.CodeGenerator("kg_casadi_gen.c")
    for name in NAMES:
        gen.add(fns[name])
    gen.generate(str(tmp) + "/")
    so = tmp / "kg_casadi_gen.so"
    t0 = time.perf_counter()
    cc = shutil.which("gcc") or "cc"
    subprocess.run(
        [cc, "-O2", "-shared", "-fPIC", "-o", str(so), str(tmp / "kg_casadi_gen.c")], check=True
    )
    return {n: casadi.external(n, str(so)) for n in NAMES}, time.perf_counter() - t0


def main(n):
    robot = Robot.default()
    kin = robot.kin
    rng = np.random.default_rng(1)
    pose = robot.home + rng.uniform(-1, 1, (2 * n, 6)) * [80, 80, 0.4, 50, 0.35, 0.35]
    r = kin.ik(pose)
    pose, q = pose[r.status == 0][:n], r.value[r.status == 0][:n]
    seed = pose + rng.normal(0, 1, pose.shape) * [0.5, 0.5, 0.005, 0.5, 0.005, 0.005]
    cm = casadi_module()
    fns = cm.functions()
    tmp = Path(tempfile.mkdtemp())
    ext, compile_s = casadi_c(fns, tmp)
    ours = cbuild.load(cbuild.compile_shared(FOLDER / "c", tmp), "paper_table1")
    args = {"ik": (pose,), "fk": (q, seed), "needle_tip": (pose,), "jacobian": (q, pose)}
    ref = {
        "ik": lambda: kin.ik(pose).value,
        "fk": lambda: kin.fk(q, previous=seed).value,
        "needle_tip": lambda: kin.needle_tip(pose),
        "jacobian": lambda: kin.jacobian(q, pose)[1],
    }
    c_ours = {
        "ik": lambda: ours.batch("ik", pose).values[0],
        "fk": lambda: ours.batch("fk_nearest", q, seed).values[0],
        "needle_tip": lambda: ours.batch("needle_tip", pose).values[0],
        "jacobian": lambda: ours.batch("jacobian", q, pose).values[1].reshape(-1, 6, 6),
    }
    pick = {"ik": 0, "fk": 0, "needle_tip": 0, "jacobian": 1}
    print(f"{n} rows; CasADi's C compiled in {compile_s:.2f} s (gcc -O2)")
    print(
        f"{'function':11} {'NumPy':>8} {'CasADi SX':>10} {'CasADi C':>9} {'our C':>8}   "
        f"(us/row)   max rel. diff. from NumPy: SX, CasADi C, our C"
    )
    for name in NAMES:
        mapped = fns[name].map(n)
        mapped_c = ext[name].map(n)
        cols = [np.asarray(a).T for a in args[name]]
        want = ref[name]()
        t_np = best(ref[name])
        t_sx = best(lambda m=mapped: m(*cols))  # noqa: B023
        t_cc = best(lambda m=mapped_c: m(*cols))  # noqa: B023
        t_c = best(c_ours[name])
        got_sx = cm.batch(fns[name], *args[name])[pick[name]]
        got_cc = cm.batch(ext[name], *args[name])[pick[name]]
        got_c = c_ours[name]()
        us = [1e6 * t / n for t in (t_np, t_sx, t_cc, t_c)]
        print(
            f"{name:11} {us[0]:8.2f} {us[1]:10.2f} {us[2]:9.2f} {us[3]:8.2f}   "
            f"{rel(got_sx, want):.1e}, {rel(got_cc, want):.1e}, {rel(got_c, want):.1e}"
        )
        if name == "fk":  # Newton from a seed can land on a neighbouring assembly mode
            off = np.abs(got_sx - want).max(-1) > 1e-9 * (1 + np.abs(want).max(-1))
            print(f"{'':11} CasADi FK rows off NumPy's nearest root: {int(off.sum())} of {n}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10_000)
