"""Optimal needle-insertion planning with CasADi: ``kinegen plan`` and a Python API.

    from kinegen.planning import Task, PlanOptions, plan, replay
    p = plan(Task(entry, target), start=q0, options=PlanOptions(objective="jerk"))

See docs/planning.md for the problem, the options and their defaults.
"""

import argparse
import json

import numpy as np

from .options import OBJECTIVES, SOLVERS, PlanOptions
from .replay import replay
from .solve import Plan, PlanningError, plan
from .task import Task, default_task

__all__ = ["Plan", "PlanOptions", "PlanningError", "Task", "default_task", "plan", "replay"]


# PlanOptions fields given on the command line as --name (units as in PlanOptions).
_FLOAT_OPTIONS = {
    "slider_velocity": "mm/s",
    "slider_acceleration": "mm/s^2",
    "angle_velocity": "rad/s",
    "angle_acceleration": "rad/s^2",
    "insertion_speed": "mm/s",
    "singularity_margin": "fraction of the home determinants",
    "max_duration": "s per phase",
    "jerk_weight": "minimum-time objective",
    "tolerance": "solver convergence tolerance",
}


def add_arguments(parser):
    d = PlanOptions()
    parser.add_argument("--entry", help="entry point x y z in {s} [mm] (default: the demo)")
    parser.add_argument("--target", help="target point x y z in {s} [mm] (default: the demo)")
    parser.add_argument("--start", help="start actuators d_1 d_2 d_3 theta_11 theta_21 theta_31")
    parser.add_argument("--objective", choices=list(OBJECTIVES), default=d.objective)
    parser.add_argument("--knots", type=int, default=d.knots, help="knots per phase")
    parser.add_argument("--durations", help="approach and insertion seconds (jerk objective)")
    parser.add_argument("--solver", choices=list(SOLVERS), default=d.solver)
    for name, unit in _FLOAT_OPTIONS.items():
        flag = "--" + name.replace("_", "-")
        parser.add_argument(flag, type=float, default=getattr(d, name), help=f"[{unit}]")
    parser.add_argument("--max-iter", type=int, default=d.max_iter, help="solver iterations")
    parser.add_argument("--expand", action=argparse.BooleanOptionalAction, default=d.expand)
    parser.add_argument(
        "--fallback",
        action=argparse.BooleanOptionalAction,
        default=d.fallback,
        help="retry with IPOPT when FATROP fails",
    )
    parser.add_argument("--refine", type=int, default=d.refine, help="between-knot refinements")
    parser.add_argument("--verbose", action="store_true", help="print the solver's iterations")
    parser.add_argument(
        "--solver-option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an option of the solver (IPOPT's or FATROP's name), repeatable",
    )
    parser.add_argument("--out", default="out/plan", help="output folder (default out/plan/)")
    parser.add_argument("--no-c", action="store_true", help="skip the C FK replay")


def _numbers(text, n, what):
    try:
        values = [float(x) for x in text.replace(",", " ").split()]
    except ValueError:
        raise ValueError(f"{what} needs {n} numbers, got {text!r}") from None
    if len(values) != n:
        raise ValueError(f"{what} needs {n} numbers, got {len(values)}")
    return np.array(values)


def _solver_options(items):
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--solver-option needs KEY=VALUE, got {item!r}")
        for cast in (int, float):
            try:
                value = cast(value)
                break
            except ValueError:
                continue
        out[key] = value
    return out


def run(args):
    from .. import render
    from ..geometry import load_geometry
    from ..robot import Robot

    robot = Robot(load_geometry(args.geometry)) if args.geometry else Robot.default()
    demo = default_task(robot)
    entry = _numbers(args.entry, 3, "--entry") if args.entry else demo.entry
    target = _numbers(args.target, 3, "--target") if args.target else demo.target
    start = _numbers(args.start, 6, "--start") if args.start else None
    durations = tuple(_numbers(args.durations, 2, "--durations")) if args.durations else None
    options = PlanOptions(
        objective=args.objective,
        knots=args.knots,
        durations=durations,
        solver=args.solver,
        max_iter=args.max_iter,
        expand=args.expand,
        fallback=args.fallback,
        refine=args.refine,
        verbose=args.verbose,
        solver_options=_solver_options(args.solver_option),
        **{name: getattr(args, name) for name in _FLOAT_OPTIONS},
    )
    task = Task(entry, target)
    result = plan(task, start=start, options=options, robot=robot)
    report = {
        "geometry": robot.geometry.name,
        "inputs_hash": render.inputs_hash(robot.geometry),
        "entry_mm": entry.tolist(),
        "target_mm": target.tolist(),
        "start": (result.start_q).tolist(),
        "objective": options.objective,
        "knots": options.knots,
        "solver": options.solver,
        "return_status": result.stats["return_status"],
        "iterations": result.stats["iterations"],
        "options": {k: v for k, v in vars(options).items() if k != "solver_options"},
        "solver_options": options.solver_options,
        "durations_s": [p.duration for p in result.phases],
        "stats": result.stats,
    }
    report["replay"] = replay(result, robot, use_c=not args.no_c)

    from .output import write_all

    files = write_all(result, robot, args.out, report)
    print(json.dumps(report, indent=2))
    print(f"wrote {', '.join(files)} to {args.out}")
    return 0
