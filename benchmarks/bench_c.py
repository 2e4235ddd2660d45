"""Benchmark: the generated C per call, against the NumPy backend and a scipy FK.

Prints a table; asserts nothing. Goals (issue 3): whole-robot FK <= 1 us and IK <= 0.2 us
per call in C, and C FK >= 1000x faster than a scipy.optimize.root FK.

The C numbers come from a small C driver (written here, built at -O2) that times a loop
over N workspace poses inside C (clock_gettime, best of R runs), so no ctypes overhead
is counted. NumPy: one pose per call, and per pose in a batch of 1e5. scipy: root
(hybr) on IK(pose) - q = 0 from home, what a user without an FK would write.

Run: python benchmarks/bench_c.py [--n 20000] [--cc gcc]
"""

import argparse
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.optimize import root

from kinegen import cbuild, paths
from kinegen import reference as ref
from kinegen.robot import Robot

FOLDER = paths.GENERATED / "paper_table1" / "c"

DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "paper_table1_kinematics.h"

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static volatile double sink;

#define BENCH(label, body)                                              \
    do {                                                                \
        double best = 1e30;                                             \
        int r, i, bad = 0;                                              \
        for (r = 0; r < R; ++r) {                                       \
            double t0 = now(), acc = 0.0;                               \
            for (i = 0; i < n; ++i) {                                   \
                body;                                                   \
            }                                                           \
            sink = acc;                                                 \
            t0 = now() - t0;                                            \
            best = t0 < best ? t0 : best;                               \
        }                                                               \
        printf("%s %.2f %d\n", label, 1e9 * best / n, bad / R);         \
    } while (0)

int main(int argc, char **argv)
{
    int n, R = 5, k;
    kg_real *pose, *q, out[36], out2[36], dets[4];
    paper_table1_fail f;
    FILE *in = fopen(argv[1], "rb");
    (void)argc;
    if (in == NULL || fread(&n, sizeof n, 1, in) != 1) {
        return 1;
    }
    pose = malloc(sizeof(kg_real) * 6 * (size_t)n);
    q = malloc(sizeof(kg_real) * 6 * (size_t)n);
    for (k = 0; k < 6 * n; ++k) {
        double v;
        if (fread(&v, sizeof v, 1, in) != 1) return 1;
        pose[k] = (kg_real)v;
    }
    for (k = 0; k < 6 * n; ++k) {
        double v;
        if (fread(&v, sizeof v, 1, in) != 1) return 1;
        q[k] = (kg_real)v;
    }
    BENCH("bottom_ik", bad += paper_table1_bottom_ik(pose + 6 * i, out, &f); acc += out[0]);
    BENCH("bottom_fk", bad += paper_table1_bottom_fk(q + 6 * i, out, &f) != 0; acc += out[0]);
    BENCH("bottom_fk_nearest",
          bad += paper_table1_bottom_fk_nearest(q + 6 * i, pose + 6 * i, out, &f) != 0;
          acc += out[0]);
    BENCH("top_ik", bad += paper_table1_top_ik(pose + 6 * i + 3, out, &f) != 0; acc += out[0]);
    BENCH("top_fk", bad += paper_table1_top_fk(q + 6 * i + 3, out, &f) != 0; acc += out[0]);
    BENCH("top_fk_nearest",
          bad += paper_table1_top_fk_nearest(q + 6 * i + 3, pose + 6 * i + 3, out, &f) != 0;
          acc += out[0]);
    BENCH("ik", bad += paper_table1_ik(pose + 6 * i, out, &f) != 0; acc += out[0]);
    BENCH("fk", bad += paper_table1_fk(q + 6 * i, out, &f) != 0; acc += out[0]);
    BENCH("fk_nearest", bad += paper_table1_fk_nearest(q + 6 * i, pose + 6 * i, out, &f) != 0;
          acc += out[0]);
    BENCH("needle_tip", bad += paper_table1_needle_tip(pose + 6 * i, out) != 0; acc += out[0]);
    BENCH("jacobian",
          bad += paper_table1_jacobian(q + 6 * i, pose + 6 * i, out, out2, dets, &f) != 0;
          acc += out[0]);
    free(pose);
    free(q);
    return 0;
}
"""


def best_of(f, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def c_times(pose, q, cc, real, opt="-O2"):
    """{function: ns per call} from the C driver."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "bench.c").write_text(DRIVER)
        data = tmp / "rows.bin"
        with data.open("wb") as fh:
            fh.write(np.int32(pose.shape[0]).tobytes())
            fh.write(np.ascontiguousarray(pose, dtype=np.float64).tobytes())
            fh.write(np.ascontiguousarray(q, dtype=np.float64).tobytes())
        exe = tmp / "bench"
        cmd = [cc, "-std=c99", opt, f"-I{FOLDER}", str(tmp / "bench.c")]
        cmd += [str(FOLDER / "paper_table1_kinematics.c"), "-o", str(exe), "-lm"]
        if real == "float":
            cmd.insert(2, "-DKG_USE_FLOAT")
        subprocess.run(cmd, check=True)
        out = subprocess.run([str(exe), str(data)], check=True, capture_output=True, text=True)
    rows = {}
    for line in out.stdout.splitlines():
        name, ns, bad = line.split()
        rows[name] = (float(ns), int(bad))
    return rows


def numpy_times(kin, pose, q, single=300):
    """{function: (ns per call one pose at a time, ns per pose in a batch)}."""
    n = pose.shape[0]
    calls = {
        "bottom_ik": (kin.bottom_ik, (pose[:, :3],)),
        "bottom_fk": (kin.bottom_fk, (q[:, :3],)),
        "top_ik": (kin.top_ik, (pose[:, 3:],)),
        "top_fk": (kin.top_fk, (q[:, 3:],)),
        "ik": (kin.ik, (pose,)),
        "fk": (kin.fk, (q,)),
        "fk_nearest": (kin.fk, (q, pose)),
        "needle_tip": (kin.needle_tip, (pose,)),
        "jacobian": (kin.jacobian, (q, pose)),
    }
    out = {}
    for name, (fn, args) in calls.items():
        batch = best_of(lambda fn=fn, args=args: fn(*args), repeat=2) / n

        def one_by_one(fn=fn, args=args):
            for i in range(single):
                fn(*[a[i] for a in args])

        out[name] = (1e9 * best_of(one_by_one, repeat=2) / single, 1e9 * batch)
    return out


def scipy_fk_time(kin, pose, q, count=100):
    """ns per FK by scipy.optimize.root on IK(pose) - q from home, and how many of the
    solves landed on the sampled pose (from home a root solve can end in another mode)."""
    home = np.asarray(kin.HOME_POSE, float)

    def solve(target):
        sol = root(lambda x: kin.ik(x).value - target, home, method="hybr", options={"xtol": 1e-12})
        return sol.x

    t0 = time.perf_counter()
    found = np.array([solve(q[i]) for i in range(count)])
    t = (time.perf_counter() - t0) / count
    hit = np.abs(found - pose[:count]).max(-1) < 1e-6
    return 1e9 * t, int(hit.sum()), count


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000, help="workspace poses in the C loop")
    ap.add_argument("--batch", type=int, default=100000, help="NumPy batch size")
    ap.add_argument("--cc", default=cbuild.find_compiler() or "cc")
    args = ap.parse_args()
    if shutil.which(args.cc) is None:
        raise SystemExit(f"bench_c: C compiler {args.cc} not found")
    robot = Robot.default()
    kin = robot.kin
    pose = ref.sample_poses(robot, args.batch, np.random.default_rng(1))
    q = kin.ik(pose).value
    ok = np.isfinite(q).all(-1)
    pose, q = pose[ok], q[ok]
    small = slice(0, args.n)
    cd = c_times(pose[small], q[small], args.cc, "double")
    cf = c_times(pose[small], q[small], args.cc, "float")
    npy = numpy_times(kin, pose, q)
    sp_ns, sp_hit, sp_count = scipy_fk_time(kin, pose, q)
    print(
        f"C: {args.cc} -O2 on this host, {min(args.n, pose.shape[0])} workspace poses; "
        f"NumPy: single pose and per pose in a batch of {pose.shape[0]}"
    )
    head = (
        f"{'function':18s} {'C double':>10s} {'C float':>10s} {'NumPy 1':>11s} {'NumPy batch':>11s}"
    )
    print(head + "   [ns per call]")
    for name in cd:
        n1, nb = npy.get(name, (float("nan"), float("nan")))
        fails = f"  ({cd[name][1]} failed)" if cd[name][1] else ""
        print(f"{name:18s} {cd[name][0]:10.1f} {cf[name][0]:10.1f} {n1:11.0f} {nb:11.1f}{fails}")
    found = f"({sp_hit}/{sp_count} found the pose)"
    print(f"{'scipy root FK':18s} {'':10s} {'':10s} {sp_ns:11.0f} {'':11s}   {found}")
    print()
    fk, ik = cd["fk"][0], cd["ik"][0]
    print(
        f"goal whole-robot FK <= 1000 ns in C: {fk:.0f} ns ({'met' if fk <= 1000 else 'NOT met'})"
    )
    print(f"goal whole-robot IK <= 200 ns in C: {ik:.0f} ns ({'met' if ik <= 200 else 'NOT met'})")
    ratio = sp_ns / fk
    print(f"goal C FK >= 1000x scipy FK: {ratio:.0f}x ({'met' if ratio >= 1000 else 'NOT met'})")


if __name__ == "__main__":
    main()
