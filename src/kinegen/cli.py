"""The command line: ``kinegen generate | build | ik | fk | plan | simulate | workspace``.

Subcommands that live in their own modules (plan, simulate, workspace) provide
``add_arguments(parser)`` and ``run(args) -> int``.
"""

import argparse
import importlib
import json
import sys

import numpy as np

from .geometry import GeometryError, default_geometry, load_geometry

EXTERNAL = {
    "plan": ("kinegen.planning", "plan a needle approach and insertion with CasADi"),
    "simulate": ("kinegen.simulate", "the paper's trajectory-tracking experiments"),
    "workspace": ("kinegen.workspace", "draw the reachable workspace"),
}


PARASITIC = ("q_x", "q_y", "psi_z")


def _geometry(args):
    return load_geometry(args.geometry) if args.geometry else default_geometry()


def cmd_generate(args):
    from . import render

    report = render.generate(_geometry(args), args.out, force=args.force)
    if report["skipped"]:
        print(f"{report['folder']}: up to date (inputs hash unchanged)")
    else:
        seconds = report["total_seconds"]
        print(f"{report['folder']}: {len(report['files'])} files in {seconds:.2f} s")
    for f in report["files"]:
        print(f"  {f}")
    return 0


def cmd_build(args):
    from .build import build

    return build(_geometry(args), args.out, n=args.samples)


def _robot(args):
    from .robot import Robot

    return Robot(_geometry(args))


def _floats(text, n, what):
    values = [float(x) for x in text.replace(",", " ").split()]
    if len(values) != n:
        raise SystemExit(f"kinegen: {what} needs {n} numbers, got {len(values)}")
    return np.array(values)


def cmd_ik(args):
    robot = _robot(args)
    pose = _floats(args.pose, 6, "--pose (p_x p_y phi q_z psi_x psi_y; mm, rad)")
    q = robot.ik(pose)
    out = {
        "pose": pose.tolist(),
        "actuators": q.tolist(),
        "names": ["d_1", "d_2", "d_3", "theta_11", "theta_21", "theta_31"],
    }
    print(json.dumps(out, indent=2))
    return 0


def cmd_fk(args):
    robot = _robot(args)
    q = _floats(args.actuators, 6, "--actuators (d_1 d_2 d_3 theta_11 theta_21 theta_31)")
    prev = _floats(args.previous, 6, "--previous") if args.previous else None
    pose = robot.fk(q, previous=prev)
    out = {
        "actuators": q.tolist(),
        "pose": pose.tolist(),
        "names": ["p_x", "p_y", "phi", "q_z", "psi_x", "psi_y"],
        "parasitic": dict(
            zip(("q_x", "q_y", "psi_z"), robot.parasitic(pose).tolist(), strict=True)
        ),
        "needle_tip": robot.needle_tip(pose).tolist(),
    }
    print(json.dumps(out, indent=2))
    return 0


def parser():
    p = argparse.ArgumentParser(prog="kinegen", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    def add(name, func, help_):
        s = sub.add_parser(name, help=help_)
        s.add_argument("--geometry", help="geometry TOML file (default: the paper's Table I)")
        s.set_defaults(func=func)
        return s

    g = add("generate", cmd_generate, "regenerate every backend")
    g.add_argument("--out", help="output root (default: generated/)")
    g.add_argument("--force", action="store_true", help="regenerate even if up to date")
    b = add("build", cmd_build, "generate, cross-check every backend, report")
    b.add_argument("--out", help="output root (default: generated/)")
    b.add_argument("--samples", type=int, default=10000, help="random poses per check")
    i = add("ik", cmd_ik, "inverse kinematics of one pose, as JSON")
    i.add_argument("--pose", required=True, help="p_x p_y phi q_z psi_x psi_y (mm, rad)")
    f = add("fk", cmd_fk, "forward kinematics of one actuator set, as JSON")
    f.add_argument("--actuators", required=True, help="d_1 d_2 d_3 theta_11 theta_21 theta_31")
    f.add_argument("--previous", help="previous pose: pick the solution nearest to it")
    for name, (module, help_) in EXTERNAL.items():
        s = add(name, None, help_)
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError:
            continue
        mod.add_arguments(s)
        s.set_defaults(func=mod.run)
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    if args.func is None:
        print(f"kinegen {args.command}: not available in this installation", file=sys.stderr)
        return 2
    try:
        return args.func(args)
    except GeometryError as err:
        print(f"kinegen: geometry error: {err}", file=sys.stderr)
        return 2
    except ValueError as err:  # KinematicsError and bad arguments
        print(f"kinegen: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
