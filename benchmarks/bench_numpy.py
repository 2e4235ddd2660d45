"""Benchmark: derivation and regeneration time, NumPy backend throughput.

Prints numbers; asserts nothing (speed targets are reported, not tested):
regenerate for a changed geometry < 20 s, IK >= 1e6 poses/s, FK >= 1e5 poses/s over the
whole workspace (issue 8), not only near home. The whole-workspace rows print wall and
CPU time (process_time: less sensitive to other jobs on a shared machine).
On a machine whose cores are busy with other jobs, multithreaded OpenBLAS waits for
them in the top FK's matrix products (plain/bernstein.py): run with
OPENBLAS_NUM_THREADS=1 there (measured 5-10x faster for those products under load).
Run: python benchmarks/bench_numpy.py [--n 100000] [--n-whole 5000 50000] [--profile]
"""

import argparse
import cProfile
import pstats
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


def best_of(f, repeat=3, clock=time.perf_counter):
    times = []
    for _ in range(repeat):
        t0 = clock()
        f()
        times.append(clock() - t0)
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
        (f"FK batch of {n} (box around home) [poses/s]", n / best_of(lambda: kin.fk(q))),
        (f"FK batch of {n}, with previous [poses/s]", n / best_of(lambda: kin.fk(q, pose))),
        (f"bottom FK batch of {n} [poses/s]", n / best_of(lambda: kin.bottom_fk(q[:, :3]))),
        (
            f"top FK batch of {n} (box around home) [poses/s]",
            n / best_of(lambda: kin.top_fk(q[:, 3:])),
        ),
    ]
    single = 200
    t_ik = best_of(lambda: [kin.ik(p) for p in pose[:single]]) / single
    t_fk = best_of(lambda: [kin.fk(x) for x in q[:single]]) / single
    rows += [("IK single pose [us/call]", t_ik * 1e6), ("FK single pose [us/call]", t_fk * 1e6)]
    return rows


def whole_workspace(robot, n, rng):
    """Whole-robot actuators and top active angles over the whole top workspace inside
    every limit (reference.sample_top_workspace: uniform, with rejection), the bottom
    from the usual sample."""
    top = ref.sample_top_workspace(robot, n, rng)
    bottom = ref.sample_poses(robot, n, rng)[:, :3]
    q = robot.kin.ik(np.column_stack([bottom, top]))
    ok = q.status == 0
    return q.value[ok], robot.kin.top_ik(top).value


def bench_whole_workspace(sizes, profile=False):
    """top_fk_all, top_fk and the whole-robot fk over the whole top workspace, per size:
    poses/s by wall clock and by CPU time."""
    robot = Robot(default_geometry(), load_numpy_module(default_geometry()))
    kin = robot.kin
    rows = []
    for n in sizes:
        q, th1 = whole_workspace(robot, n, np.random.default_rng(2))
        m = len(q)
        for name, f, args in (
            (f"top_fk_all, whole workspace, {n}", kin.top_fk_all, th1),
            (f"top_fk (global), whole workspace, {n}", kin.top_fk, th1),
            (f"fk (robot), whole workspace, {m}", kin.fk, q),
        ):
            count = len(args)
            rows.append((f"{name} [poses/s]", count / best_of(lambda f=f, a=args: f(a))))
            cpu = best_of(lambda f=f, a=args: f(a), clock=time.process_time)
            rows.append((f"{name} [poses/s, CPU]", count / cpu))
    if profile:  # where a whole-workspace top_fk_all spends its time, by stage
        prof = cProfile.Profile(time.process_time)
        prof.runcall(kin.top_fk_all, th1)
        stats = pstats.Stats(prof).sort_stats("cumulative")
        stats.print_stats("top_fk|top_global|bernstein|top_terms|top_newton|kinematics", 20)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100000)
    ap.add_argument(
        "--n-whole", type=int, nargs="+", default=[5000, 50000], help="whole-workspace sizes"
    )
    ap.add_argument("--skip-generation", action="store_true")
    ap.add_argument("--profile", action="store_true", help="cProfile of top_fk_all too")
    args = ap.parse_args()
    rows = [] if args.skip_generation else bench_generation()
    rows += bench_throughput(args.n)
    rows += bench_whole_workspace(args.n_whole, args.profile)
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value:12.4g}")


if __name__ == "__main__":
    main()
