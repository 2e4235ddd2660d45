"""Optimal needle-insertion planning with CasADi: ``kinegen plan`` and a Python API.

    from kinegen.planning import Task, PlanOptions, plan, replay
    p = plan(Task(entry, target), start=q0, options=PlanOptions(objective="jerk"))

See docs/planning.md for the problem, the options and their defaults.
"""

import json

import numpy as np

from .options import PlanOptions
from .replay import replay
from .solve import Plan, PlanningError, plan
from .task import Task, default_task

__all__ = ["Plan", "PlanOptions", "PlanningError", "Task", "default_task", "plan", "replay"]


def add_arguments(parser):
    parser.add_argument("--entry", help="entry point x y z in {s} [mm] (default: the demo)")
    parser.add_argument("--target", help="target point x y z in {s} [mm] (default: the demo)")
    parser.add_argument("--start", help="start actuators d_1 d_2 d_3 theta_11 theta_21 theta_31")
    parser.add_argument("--objective", choices=["time", "jerk"], default="time")
    parser.add_argument("--knots", type=int, default=PlanOptions.knots, help="knots per phase")
    parser.add_argument("--durations", help="approach and insertion seconds (jerk objective)")
    parser.add_argument("--out", default="out/plan", help="output folder (default out/plan/)")
    parser.add_argument("--no-c", action="store_true", help="skip the C FK replay")


def _numbers(text, n, what):
    values = [float(x) for x in text.replace(",", " ").split()]
    if len(values) != n:
        raise ValueError(f"{what} needs {n} numbers, got {len(values)}")
    return np.array(values)


def run(args):
    from ..geometry import load_geometry
    from ..robot import Robot

    robot = Robot(load_geometry(args.geometry)) if args.geometry else Robot.default()
    demo = default_task(robot)
    entry = _numbers(args.entry, 3, "--entry") if args.entry else demo.entry
    target = _numbers(args.target, 3, "--target") if args.target else demo.target
    start = _numbers(args.start, 6, "--start") if args.start else None
    durations = tuple(_numbers(args.durations, 2, "--durations")) if args.durations else None
    options = PlanOptions(objective=args.objective, knots=args.knots, durations=durations)
    result = plan(Task(entry, target), start=start, options=options, robot=robot)
    report = {"stats": result.stats, "durations_s": [p.duration for p in result.phases]}
    report["replay"] = replay(result, robot, use_c=not args.no_c)
    report["entry"], report["target"] = entry.tolist(), target.tolist()

    from .output import write_all

    files = write_all(result, robot, args.out, report)
    print(json.dumps(report, indent=2))
    print(f"wrote {', '.join(files)} to {args.out}")
    return 0
