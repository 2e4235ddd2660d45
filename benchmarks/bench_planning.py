"""Planning time at 50, 100 and 200 knots per phase, and the replay deviations.

    python benchmarks/bench_planning.py [knots ...]

Prints one row per (objective, knots): wall time of ``plan`` (building the Opti
problem, expanding it to SX, IPOPT), IPOPT iterations, the phase durations and the
needle tip's deviation from the insertion line replayed through the NumPy and C FK at
the knots and at 1 kHz. The minimum-jerk row uses fixed durations (1.5 s, 9 s) so it
times one solve; ``kinegen plan --objective jerk`` without --durations first solves
for minimum time.
"""

import sys
import time

from kinegen.planning import PlanningError, PlanOptions, default_task, plan, replay
from kinegen.robot import Robot


def main(knots, objectives=("jerk", "time")):
    robot = Robot.default()
    task = default_task(robot)
    plan(task, options=PlanOptions(knots=8), robot=robot)  # warm: imports, Functions
    print(
        f"{'objective':9} {'knots':>5} {'plan s':>7} {'iter':>5} {'T_a s':>6} {'T_i s':>6} "
        f"{'knots dev mm':>12} {'1kHz dev mm':>11} {'C 1kHz dev mm':>13}"
    )
    for objective in objectives:
        for n in knots:
            durations = (1.5, 9.0) if objective == "jerk" else None
            opts = PlanOptions(objective=objective, knots=n, durations=durations)
            t0 = time.perf_counter()
            try:
                p = plan(task, options=opts, robot=robot)
            except PlanningError as err:
                print(f"{objective:9} {n:5d} {time.perf_counter() - t0:7.2f} failed: {err}")
                continue
            seconds = time.perf_counter() - t0
            r = replay(p, robot)
            c = r.get("c_max_line_deviation_1kHz_mm", float("nan"))
            print(
                f"{objective:9} {n:5d} {seconds:7.2f} {p.stats['ipopt_iterations']:5d} "
                f"{p.approach.duration:6.3f} {p.insertion.duration:6.3f} "
                f"{r['numpy_max_line_deviation_knots_mm']:12.2e} "
                f"{r['numpy_max_line_deviation_1kHz_mm']:11.2e} {c:13.2e}",
                flush=True,
            )


if __name__ == "__main__":
    words = sys.argv[1:]
    chosen = tuple(w for w in words if w in ("time", "jerk")) or ("jerk", "time")
    main([int(w) for w in words if w.isdigit()] or [50, 100, 200], chosen)
