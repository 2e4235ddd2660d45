"""Planning time per solver, knot count and objective, re-planning, and the replay.

    python benchmarks/bench_planning.py [time|jerk ...] [fatrop|ipopt ...] [knots ...]
    python benchmarks/bench_planning.py tasks [fatrop|ipopt ...] [knots ...]

Table 1, one row per (solver, objective, knots, call): wall time of ``plan`` (and
its CPU time, which a loaded machine inflates less) split
into build (problem set-up and CasADi's set-up of the NLP Functions and the solver:
paid on the first call of a geometry, knot count and objective, then cached), solve
(the solver's own wall time) and, within solve, eval (evaluating the NLP's functions
and derivatives; the rest is the solver's linear algebra and line search), the
iterations of each trajectory solve (minimum time: a minimum-jerk solve over safe
durations, then the warm-started minimum-time one), the solver that finished (without
fallback: a failure is a failure), the phase durations, the needle tip's deviation
from the line replayed through the NumPy FK at the knots and at 1 kHz, the largest
velocity over its limit at 1 kHz and the samples whose FK status is not OK (a limit
crossed between knots). "first" is the first call in the process (FATROP's set-up is
saved to the cache folder, so a first call pays it only on a machine and cache folder
that has not run that knot count: set KINEGEN_CACHE to an empty folder to measure it),
"again" the repeated one, "replan" a warm start after the target moved 2 mm. The minimum-jerk
rows use fixed durations (1.5 s, 9 s) so they time one solve. Both solvers run in the
same process, so their rows share the load of the machine.

Table 2 (``tasks``): minimum time on the demo and five other tasks (entries, depths,
axis tilts), converged or not, per solver and knot count.
"""

import sys
import time

import numpy as np

from kinegen.planning import PlanningError, PlanOptions, Task, default_task, plan, replay
from kinegen.robot import Robot

HEAD = (
    f"{'solver':6} {'obj':4} {'knots':>5} {'call':>6} {'plan s':>7} {'cpu s':>7} {'build s':>7} "
    f"{'solve s':>7} {'eval s':>6} {'iterations':>10} {'T_a s':>6} {'T_i s':>6} "
    f"{'knots dev mm':>12} {'1kHz dev mm':>11} {'v/vmax':>6} {'viol':>4}"
)


def main(knots, objectives, solvers):
    robot = Robot.default()
    task = default_task(robot)
    print(HEAD)
    for objective in objectives:
        for n in knots:
            for solver in solvers:
                durations = (1.5, 9.0) if objective == "jerk" else None
                opts = PlanOptions(
                    objective=objective,
                    knots=n,
                    durations=durations,
                    solver=solver,
                    refine=0,
                    fallback=False,
                )
                first = row(robot, task, opts, "first")
                row(robot, task, opts, "again")
                if first is not None:
                    moved = Task(task.entry, task.target + np.array([2.0, 0.0, 0.0]))
                    row(robot, moved, opts, "replan", previous=first)


def row(robot, task, opts, call, previous=None):
    head = f"{opts.solver:6} {opts.objective:4} {opts.knots:5d} {call:>6}"
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        p = plan(task, options=opts, robot=robot, previous=previous)
    except PlanningError as err:
        print(f"{head} {time.perf_counter() - t0:7.2f} failed: {err}", flush=True)
        return None
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    r = replay(p, robot, use_c=False)
    s = p.stats
    its = "+".join(str(i) for i in s["iterations_all"])
    v = max(r["approach_max_velocity_ratio_1kHz"], r["insertion_max_velocity_ratio_1kHz"])
    print(
        f"{head} {seconds:7.2f} {cpu:7.2f} {s['build_seconds']:7.2f} {s['solve_seconds']:7.2f} "
        f"{s['eval_seconds']:6.2f} {its:>10} {p.approach.duration:6.3f} "
        f"{p.insertion.duration:6.3f} {r['numpy_max_line_deviation_knots_mm']:12.2e} "
        f"{r['numpy_max_line_deviation_1kHz_mm']:11.2e} {v:6.3f} "
        f"{r['limit_violations_1kHz']:4d}",
        flush=True,
    )
    return p


def tasks(robot):
    """(name, Task): the demo and five others around the home needle tip."""
    tip = robot.needle_tip(robot.home)
    out = [("demo", default_task(robot))]
    for offset, tilt, azimuth, depth in (
        ((10.0, 15.0, -5.0), 10.0, 0.0, 20.0),  # the one IPOPT once failed at 200 knots
        ((-12.0, 8.0, 0.0), 0.0, 0.0, 25.0),
        ((15.0, -10.0, 5.0), 20.0, 45.0, 20.0),
        ((0.0, -18.0, -3.0), 5.0, 200.0, 30.0),
        ((-8.0, -12.0, 4.0), 15.0, 300.0, 15.0),
    ):
        t, a = np.radians(tilt), np.radians(azimuth)
        axis = np.array([np.sin(t) * np.cos(a), np.sin(t) * np.sin(a), np.cos(t)])
        entry = tip + np.array(offset)
        name = f"entry {offset} tilt {tilt:g} deg az {azimuth:g} depth {depth:g}"
        out.append((name, Task(entry, entry + depth * axis)))
    return out


def convergence(knots, solvers):
    robot = Robot.default()
    cols = f"{'solver':6} {'knots':>5} {'plan s':>7} {'iterations':>10}"
    print(f"{cols} {'T_a s':>6} {'T_i s':>6}  task")
    for name, task in tasks(robot):
        for n in knots:
            for solver in solvers:
                opts = PlanOptions(objective="time", knots=n, solver=solver, fallback=False)
                t0 = time.perf_counter()
                try:
                    p = plan(task, options=opts, robot=robot)
                except PlanningError as err:
                    print(
                        f"{solver:6} {n:5d} {time.perf_counter() - t0:7.2f} failed: {err}  {name}"
                    )
                    continue
                its = "+".join(str(i) for i in p.stats["iterations_all"])
                # refine: a plan crossing a limit between knots is made again with 2 n
                more = f" (refined to {p.options.knots} knots)" if p.options.knots != n else ""
                print(
                    f"{solver:6} {n:5d} {time.perf_counter() - t0:7.2f} {its:>10} "
                    f"{p.approach.duration:6.3f} {p.insertion.duration:6.3f}  {name}{more}",
                    flush=True,
                )


if __name__ == "__main__":
    words = sys.argv[1:]
    objectives = tuple(w for w in words if w in ("time", "jerk")) or ("jerk", "time")
    solvers = tuple(w for w in words if w in ("fatrop", "ipopt")) or ("fatrop", "ipopt")
    knots = [int(w) for w in words if w.isdigit()] or [50, 100, 200, 500]
    if "tasks" in words:
        convergence(knots, solvers)
    else:
        main(knots, objectives, solvers)
