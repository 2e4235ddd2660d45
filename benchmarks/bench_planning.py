"""Planning time at 50, 100 and 200 knots per phase, and the replay deviations.

    python benchmarks/bench_planning.py [time|jerk ...] [knots ...]

Prints one row per (objective, knots, call): wall time of ``plan``, split into build
(the Opti calls plus CasADi's setup of the NLP Functions and IPOPT) and solve (IPOPT's
own wall time), summed over the trajectory solves (minimum time: a minimum-jerk solve
over safe durations, then the warm-started minimum-time one), the last solve's IPOPT
iterations, the phase durations and the needle tip's deviation from the insertion line
replayed through the NumPy and C FK at the knots and at 1 kHz. Each case runs twice
("first", "again") to show what a repeated call costs. The minimum-jerk row uses
fixed durations (1.5 s, 9 s) so it times one solve.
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
        f"{'objective':9} {'knots':>5} {'call':>5} {'plan s':>7} {'build s':>7} "
        f"{'solve s':>7} {'iter':>5} {'T_a s':>6} {'T_i s':>6} "
        f"{'knots dev mm':>12} {'1kHz dev mm':>11} {'C 1kHz dev mm':>13}"
    )
    for objective in objectives:
        for n in knots:
            durations = (1.5, 9.0) if objective == "jerk" else None
            opts = PlanOptions(objective=objective, knots=n, durations=durations)
            for call in ("first", "again"):
                row(robot, task, opts, call)


def row(robot, task, opts, call):
    head = f"{opts.objective:9} {opts.knots:5d} {call:>5}"
    t0 = time.perf_counter()
    try:
        p = plan(task, options=opts, robot=robot)
    except PlanningError as err:
        print(f"{head} {time.perf_counter() - t0:7.2f} failed: {err}", flush=True)
        return
    seconds = time.perf_counter() - t0
    r = replay(p, robot)
    c = r.get("c_max_line_deviation_1kHz_mm", float("nan"))
    s = p.stats
    print(
        f"{head} {seconds:7.2f} {s['build_seconds']:7.2f} {s['solve_seconds']:7.2f} "
        f"{s['ipopt_iterations']:5d} {p.approach.duration:6.3f} {p.insertion.duration:6.3f} "
        f"{r['numpy_max_line_deviation_knots_mm']:12.2e} "
        f"{r['numpy_max_line_deviation_1kHz_mm']:11.2e} {c:13.2e}",
        flush=True,
    )


if __name__ == "__main__":
    words = sys.argv[1:]
    chosen = tuple(w for w in words if w in ("time", "jerk")) or ("jerk", "time")
    main([int(w) for w in words if w.isdigit()] or [50, 100, 200], chosen)
