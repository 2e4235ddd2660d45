"""Benchmark: derivation and regeneration time, NumPy backend throughput.

Prints numbers; asserts nothing (speed targets are reported, not tested):
regenerate for a changed geometry < 20 s, IK >= 1e6 poses/s, FK >= 1e5 poses/s.
Run: python benchmarks/bench_numpy.py [--n 100000]
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from kinegen import reference as ref
from kinegen import render
from kinegen.derivation import description
from kinegen.geometry import default_geometry, load_geometry
from kinegen.robot import Robot, load_numpy_module

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "asymmetric.toml"


def best_of(f, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def bench_generation():
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        description.symbolic_kernels.cache_clear()
        t0 = time.perf_counter()
        render.generate(default_geometry(), tmp, force=True)
        rows.append(("derive + render default, cold (all backends)", time.perf_counter() - t0))
        t0 = time.perf_counter()
        render.generate(load_geometry(EXAMPLE), tmp, force=True)
        rows.append(("regenerate for a changed geometry (warm)", time.perf_counter() - t0))
    return rows


def bench_throughput(n):
    robot = Robot(default_geometry(), load_numpy_module(default_geometry()))
    pose = ref.sample_poses(robot, n, np.random.default_rng(1))
    q = robot.ik(pose)
    kin = robot.kin
    rows = [
        (f"IK batch of {n} [poses/s]", n / best_of(lambda: kin.ik(pose))),
        (f"FK batch of {n} [poses/s]", n / best_of(lambda: kin.fk(q))),
        (f"FK batch of {n}, with previous [poses/s]", n / best_of(lambda: kin.fk(q, pose))),
        (f"bottom FK batch of {n} [poses/s]", n / best_of(lambda: kin.bottom_fk(q[:, :3]))),
        (f"top FK batch of {n} [poses/s]", n / best_of(lambda: kin.top_fk(q[:, 3:]))),
    ]
    # The whole top workspace inside every limit (not a box around home).
    whole = ref.sample_top_workspace(robot, n, np.random.default_rng(2))
    th1 = kin.top_ik(whole).value
    rows += [
        (f"top FK (global), whole workspace, {n} [poses/s]", n / best_of(lambda: kin.top_fk(th1))),
        (f"top_fk_all, whole workspace, {n} [poses/s]", n / best_of(lambda: kin.top_fk_all(th1))),
    ]
    single = 200
    t_ik = best_of(lambda: [kin.ik(p) for p in pose[:single]]) / single
    t_fk = best_of(lambda: [kin.fk(x) for x in q[:single]]) / single
    rows += [("IK single pose [us/call]", t_ik * 1e6), ("FK single pose [us/call]", t_fk * 1e6)]
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100000)
    ap.add_argument("--skip-generation", action="store_true")
    args = ap.parse_args()
    rows = [] if args.skip_generation else bench_generation()
    rows += bench_throughput(args.n)
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value:12.4g}")


if __name__ == "__main__":
    main()
