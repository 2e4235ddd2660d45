"""Benchmark: instructions per call of every public C function on its processor.

The generated C with its target/ harness, built at -O2 for a Cortex-M4F (float,
mps2-an386) and a Cortex-M7 with double FPU (double, mps2-an500), run under
qemu-system-arm -icount shift=0 (one instruction per virtual ns; exact to about +-4,
see target/<name>_target.c). Rows: kinegen.target's whole-workspace sample (uniform over
the IK-valid poses, denser near the lowest q_z, just inside every edge and every
type-II singular boundary) with previous = the pose moved by one 1 kHz tick of tracking
(0.5 mm, 0.005 rad), then the adversarial rows (hostile values, actuators on and beyond
the limits, random actuators, bad previous). Prints a table of mean and worst
instructions per function, over the workspace rows and over all rows, with
worst/mean; asserts nothing.

Run: python benchmarks/bench_target.py [--n 5000] [--random 1000] [--targets m4 m7]
     [--write]   also store the counts (workspace mean and worst, worst of all rows)
                 in src/kinegen/backends/target_counts.py for this geometry; then
                 `kinegen generate --force` states them in the C header, and
                 tests/test_c_target.py checks its own sample against them.
"""

import argparse
import pprint
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from kinegen import paths, target
from kinegen.robot import Robot

FOLDER = paths.GENERATED / "paper_table1" / "c"
TRACKING = np.array([0.5, 0.5, 0.005, 0.5, 0.005, 0.005])  # one 1 kHz tick, mm and rad
# The budgets of issue 14 (Cortex-M4F, float), instructions worst case (and worst/mean
# <= 3 for each).
GOALS = {"ik": 2_000, "fk": 60_000, "fk_nearest": 10_000}
RATIO_GOAL = 3.0


def rows(kin, n, n_random, seed=14):
    rng = np.random.default_rng(seed)
    ws = target.workspace(kin, rng, n)
    adv = target.adversarial(kin, rng, n_random)
    prev = ws["pose"] + rng.normal(0.0, TRACKING, ws["pose"].shape)
    data = {
        "pose": np.concatenate([ws["pose"], adv["pose"]]),
        "q": np.concatenate([ws["q"], adv["q"]]),
        "previous": np.concatenate([prev, adv["previous"]]),
    }
    return data, len(ws["pose"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=5000, help="uniform workspace poses")
    ap.add_argument("--random", type=int, default=1000, help="random actuator rows")
    ap.add_argument("--targets", nargs="+", default=["m4", "m7"], choices=sorted(target.TARGETS))
    ap.add_argument("--write", action="store_true", help="store the counts for the header")
    args = ap.parse_args()
    if args.write and sorted(args.targets) != ["m4", "m7"]:
        ap.error("--write needs both targets")
    measured = {}
    kin = Robot.default().kin
    data, n_ws = rows(kin, args.n, args.random)
    calls = target.calls(kin, data)
    print(f"rows: {n_ws} workspace, {len(data['pose']) - n_ws} adversarial")
    with tempfile.TemporaryDirectory(prefix="kinegen-target-") as tmp:
        for which in args.targets:
            info = target.TARGETS[which]
            elf = target.build(FOLDER, tmp, which)
            out = target.run(elf, which, calls, kin.POLY_DEGREE + 1)
            measured[which] = {
                name: (
                    round(float(r.instructions[:n_ws].mean())),
                    int(r.instructions[:n_ws].max()),
                    int(r.instructions.max()),
                )
                for name, r in out.items()
            }
            print(
                f"\n{info['cpu']} ({info['machine']}, {info['real']}, -O2): instructions per call"
            )
            print(
                "| function | workspace mean | workspace worst | all rows mean | all rows worst "
                "| worst/mean | OK (workspace) |"
            )
            print("|---|---:|---:|---:|---:|---:|---:|")
            for name, r in out.items():
                ws, allr = r.instructions[:n_ws], r.instructions
                ok = float(np.mean(r.status[:n_ws] == 0))
                print(
                    f"| {name} | {ws.mean():,.0f} | {ws.max():,} | {allr.mean():,.0f} | "
                    f"{allr.max():,} | {allr.max() / allr.mean():.2f} | {ok:.3f} |"
                )
            if which == "m4":
                for name, goal in GOALS.items():
                    ins = out[name].instructions
                    worst, ratio = int(ins.max()), ins.max() / ins.mean()
                    verdict = "met" if worst <= goal and ratio <= RATIO_GOAL else "NOT met"
                    print(
                        f"goal {name} <= {goal:,} worst, worst/mean <= {RATIO_GOAL:g}: "
                        f"{worst:,}, {ratio:.2f} ({verdict})"
                    )
                # Tracking: the fast path answers alone where its certificate holds.
                ws = out["fk_nearest"].instructions[:n_ws]
                p = np.percentile(ws, [50, 90, 99])
                fast = float(np.mean(ws <= GOALS["fk_nearest"]))
                print(
                    f"fk_nearest over the tracking rows: median {p[0]:,.0f}, p90 {p[1]:,.0f}, "
                    f"p99 {p[2]:,.0f}; {fast:.1%} within {GOALS['fk_nearest']:,}"
                )
    if args.write:
        write_counts(Robot.default().geometry.sha256, n_ws, len(data["pose"]) - n_ws, measured)


def write_counts(sha256, n_ws, n_adv, measured):
    """Store the counts for one geometry in kinegen/backends/target_counts.py."""
    from kinegen.backends import target_counts

    path = Path(target_counts.__file__)
    counts = dict(target_counts.COUNTS)
    counts[sha256] = {
        "sample": f"{n_ws} workspace rows (mean, worst) and {n_adv} adversarial ones (all)",
        **measured,
    }
    text = path.read_text()
    head = text[: text.index("COUNTS = ")]
    path.write_text(head + "COUNTS = " + pprint.pformat(counts, width=88, sort_dicts=False) + "\n")
    subprocess.run(["ruff", "format", "-q", str(path)], check=False)
    print(f"wrote {path}; run `kinegen generate --force` to state them in the header")


if __name__ == "__main__":
    main()
