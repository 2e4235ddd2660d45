"""The command line: ``kinegen generate | build | ik | fk | plan | simulate | workspace``.

Subcommands that live in their own modules (plan, simulate, workspace) provide
``add_arguments(parser)`` and ``run(args) -> int``.

Exit status, one meaning each (README "Exit status"; tests/test_cli.py checks each):

== ============================================================================
0  success (also when the reader of a pipe stops early: ``kinegen generate | head``)
1  a kinematics failure: unreachable pose, joint limit, singular, no convergence
   (in batch mode: at least one row failed; every row is still written)
2  a bad geometry file (the message names the file and the key)
3  a check failed (``kinegen build`` printed FAIL; a simulation lost a step)
4  an output was refused or a file could not be read or written (another
   geometry's output in the way, a symlink, a missing --input file)
64 a usage error: unknown option, missing argument, a bad number or a bad value
130 interrupted (Ctrl-C)
== ============================================================================
"""

from __future__ import annotations

import argparse
import importlib
import io
import json
import math
import os
import re
import sys
from collections.abc import Sequence
from typing import IO, TYPE_CHECKING, Any, NoReturn

import numpy as np

from . import __version__
from . import progress as _progress
from .geometry import Geometry, GeometryError, geometry_or_default
from .names import (  # noqa: F401  (the exit statuses are part of the CLI's interface)
    ACTUATOR_NAMES,
    EXIT_CHECK_FAILED,
    EXIT_GEOMETRY,
    EXIT_INTERRUPTED,
    EXIT_KINEMATICS,
    EXIT_OK,
    EXIT_OUTPUT,
    EXIT_USAGE,
    PARASITIC_NAMES,
    POSE_NAMES,
)

if TYPE_CHECKING:
    from .robot import KinematicsError, Robot


EXTERNAL = {
    "plan": ("kinegen.planning", "plan a needle approach and insertion with CasADi"),
    "simulate": ("kinegen.simulate", "the paper's trajectory-tracking experiments"),
    "workspace": ("kinegen.workspace", "draw the reachable workspace"),
    "calibrate": ("kinegen.calibration", "kinematic calibration from tracker measurements"),
    "tolerance": ("kinegen.tolerance", "needle-tip error budget from parameter tolerances"),
}

# The backends' names (kinegen.backends.ORDER), without importing their printers (SymPy).
BACKEND_NAMES = ("python", "c", "casadi")
TIP = ("tip_x", "tip_y", "tip_z")
# Angles beyond these (rad) are not poses of this robot: typed in degrees, most likely.
DEGREE_HINT = {"phi": 2 * math.pi, "psi_x": math.pi / 2, "psi_y": math.pi / 2}
DEGREE_HINT.update({n: 2 * math.pi for n in ACTUATOR_NAMES[3:]})


_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class UsageError(Exception):
    """A bad command line (a number that is not one, a wrong count, a bad value)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # argparse's usage errors exit EXIT_USAGE, not 2
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def _geometry(args: argparse.Namespace) -> Geometry:
    return geometry_or_default(args.geometry)


def _say(text: str) -> None:
    _progress.say(text)


# ----------------------------------------------------------------------- generate
def cmd_generate(args: argparse.Namespace) -> int:
    """``kinegen generate``: render the backends into ``--out``/<name>/ (./generated)."""
    from . import render

    geometry = _geometry(args)
    report = render.generate(geometry, args.out, backends=args.backend, force=args.force)
    _progress.done()
    if report["skipped"]:
        print(f"{report['folder']}: up to date (inputs hash unchanged, files match the manifest)")
    else:
        seconds = report["total_seconds"]
        why = report.get("reason", "")
        print(f"{report['folder']}: {len(report['files'])} files in {seconds:.2f} s ({why})")
    for f in report["files"]:
        print(f"  {f}")
    return EXIT_OK


# -------------------------------------------------------------------------- build
def cmd_build(args: argparse.Namespace) -> int:
    """``kinegen build``: generate, cross-check every backend, report (text or JSON)."""
    from .build import build

    if args.samples < 1:
        raise UsageError(f"--samples must be a whole number >= 1, got {args.samples}")
    code = build(_geometry(args), args.out, n=args.samples, as_json=args.json)
    return EXIT_OK if code == 0 else EXIT_CHECK_FAILED


# ---------------------------------------------------------------------- ik and fk
def _robot(args: argparse.Namespace) -> Robot:
    from .robot import Robot

    geometry = _geometry(args)
    _say(f"loading the kinematics of {geometry.name}")
    robot = Robot(geometry)
    _progress.done()
    return robot


def _floats(text: str, n: int, what: str) -> np.ndarray:
    parts = text.replace(",", " ").split()
    values = []
    for i, x in enumerate(parts):
        try:
            values.append(float(x))
        except ValueError:
            raise UsageError(f"{what}: value {i + 1} {x!r} is not a number") from None
    if len(values) != n:
        raise UsageError(f"{what} needs {n} numbers, got {len(values)}")
    return np.array(values)


def _warn_degrees(values: np.ndarray, names: Sequence[str], where: str) -> None:
    """Warn (stderr) about angles too large to be radians of this robot."""
    rows = np.atleast_2d(values)
    for j, name in enumerate(names):
        bound = DEGREE_HINT.get(name)
        if bound is None:
            continue
        big = np.flatnonzero(np.abs(rows[:, j]) > bound)
        if big.size:
            v = rows[big[0], j]
            at = f" (row {big[0] + 1}, and {big.size - 1} more)" if rows.shape[0] > 1 else ""
            print(
                f"kinegen: warning: {where} {name} = {v:g}{at} looks like degrees; angles "
                f"are in rad ({v:g} deg = {math.radians(v):.6g} rad)",
                file=sys.stderr,
            )


def _limit_detail(
    robot: Robot,
    err: KinematicsError,
    pose: np.ndarray | None = None,
    q: np.ndarray | None = None,
) -> str:
    """': theta_31 = 25.3 deg, allowed [-100, 20] deg' for a JOINT_LIMIT error, or ''."""
    from .status import CODE, LIMIT

    kin, i = robot.kin, err.leg - 1
    if err.status != CODE["JOINT_LIMIT"]:
        return ""
    try:
        if err.limit == LIMIT["STROKE"] and 0 <= i < 3:
            if q is not None:
                d = q[i]
            elif pose is not None:  # the unclamped IK value (the checked one is NaN)
                proj, disc = kin.bottom_ik_terms(pose[:3])
                d = (proj - kin.ROD_SIDES * np.sqrt(np.maximum(disc, 0.0)))[i]
            else:
                return ""
            lo, hi = kin.STROKE_MIN[i], kin.STROKE_MAX[i]
            return f": {ACTUATOR_NAMES[i]} = {d:.6g} mm, allowed [{lo:g}, {hi:g}] mm"
        if err.limit == LIMIT["ACTIVE_ANGLE"] and 3 <= i < 6:
            if q is not None:
                theta = q[i]
            elif pose is not None:
                theta = kin.top_ik_solution(pose[3:])[2][i - 3]
            else:
                return ""
            lo, hi = math.degrees(kin.THETA_MIN), math.degrees(kin.THETA_MAX)
            return (
                f": {ACTUATOR_NAMES[i]} = {math.degrees(theta):.6g} deg ({theta:.6g} rad), "
                f"allowed [{lo:.6g}, {hi:.6g}] deg"
            )
        if err.limit == LIMIT["TILT"] and pose is not None:
            cos_tilt = float(np.ravel(kin.top_ik_solution(pose[3:])[5])[0])
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, cos_tilt))))
            bound = math.degrees(math.acos(kin.COS_TILT_LIMIT))
            return f": tilt = {tilt:.6g} deg, allowed <= {bound:.6g} deg"
        if err.limit == LIMIT["CONE"]:
            bound = math.degrees(math.acos(kin.COS_CONE_LIMIT))
            return f": S-joint cone half-angle allowed <= {bound:.6g} deg"
    except Exception:  # a detail is a courtesy: the status itself is already reported
        return ""
    return ""


def _read_rows(source: str, n: int, what: str) -> np.ndarray:
    """(m, n) floats from a CSV or NPY file, or stdin ('-'); a header line is skipped."""
    if source == "-":
        raw = sys.stdin.buffer.read()
        name = "stdin"
    else:
        name = source
        try:
            with open(source, "rb") as f:
                raw = f.read()
        except OSError as exc:
            raise OSError(f"--input {source}: {exc.strerror or exc}") from None
    if raw[:6] == b"\x93NUMPY":
        try:
            rows = np.load(io.BytesIO(raw), allow_pickle=False)
        except ValueError as exc:
            raise UsageError(f"{name}: not a readable .npy array ({exc})") from None
        rows = np.asarray(rows)
        if rows.ndim != 2 or rows.shape[1] != n or rows.dtype.kind not in "fiu":
            raise UsageError(
                f"{name}: a .npy of shape (m, {n}) real numbers ({what}) was expected, "
                f"got shape {rows.shape} of {rows.dtype}"
            )
        return rows.astype(float)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise UsageError(f"{name}: neither a .npy array nor UTF-8 CSV text") from None
    out: list[list[float]] = []
    first = True
    for lineno, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        cells = line.replace(",", " ").replace(";", " ").split()
        try:
            values = [float(c) for c in cells]
        except ValueError:
            if first and all(_NAME.fullmatch(c) for c in cells):
                first = False  # a header line: column names only
                continue
            raise UsageError(f"{name}: line {lineno}: not {n} numbers: {line[:60]!r}") from None
        first = False
        if len(values) != n:
            raise UsageError(
                f"{name}: line {lineno}: {n} numbers ({what}) needed, got {len(values)}"
            )
        out.append(values)
    if not out:
        raise UsageError(f"{name}: no rows ({what}, {n} numbers per line)")
    return np.array(out, dtype=float)


def _write_rows(out: IO[str], fmt: str, columns: Sequence[str], rows: list[dict[str, Any]]) -> None:
    if fmt == "jsonl":
        for row in rows:
            out.write(json.dumps(row) + "\n")
        return
    out.write(",".join(columns) + "\n")
    for row in rows:
        out.write(",".join(_cell(row[c]) for c in columns) + "\n")


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else "nan"
    return str(v)


def _status_cells(result: Any, i: int) -> dict[str, Any]:
    from .status import STATUS, describe_status

    s, leg, lim = (int(np.ravel(a)[i]) for a in (result.status, result.leg, result.limit))
    return {"status": STATUS[s][0], "leg": leg, "message": describe_status(s, leg, lim)}


def cmd_ik(args: argparse.Namespace) -> int:
    """``kinegen ik``: inverse kinematics of one pose (JSON) or a batch (CSV/JSON lines)."""
    from .robot import KinematicsError

    if (args.pose is None) == (args.input is None):
        raise UsageError("give one of --pose POSE or --input FILE ('-' for stdin)")
    if args.input is not None:
        poses = _read_rows(args.input, 6, "p_x p_y phi q_z psi_x psi_y")
        _warn_degrees(poses, POSE_NAMES, "--input")
        robot = _robot(args)
        _say(f"inverse kinematics of {len(poses)} poses")
        r = robot.ik(poses, check=False)
        _progress.done()
        rows = []
        for i in range(len(poses)):
            row = dict(zip(ACTUATOR_NAMES, map(float, r.value[i]), strict=True))
            rows.append(row | _status_cells(r, i))
        _write_rows(sys.stdout, args.format, [*ACTUATOR_NAMES, "status", "leg", "message"], rows)
        return EXIT_OK if np.all(np.asarray(r.status) == 0) else EXIT_KINEMATICS
    pose = _floats(args.pose, 6, "--pose (p_x p_y phi q_z psi_x psi_y; mm, rad)")
    _warn_degrees(pose, POSE_NAMES, "--pose")
    robot = _robot(args)
    try:
        q = robot.ik(pose)
    except KinematicsError as err:
        raise _detailed(err, _limit_detail(robot, err, pose=pose)) from None
    out = {"pose": pose.tolist(), "actuators": q.tolist(), "names": list(ACTUATOR_NAMES)}
    print(json.dumps(out, indent=2))
    return EXIT_OK


class _DetailedError(ValueError):
    """A KinematicsError's message with the value and the bound appended."""


def _detailed(err: Exception, detail: str) -> Exception:
    return _DetailedError(f"{err}{detail}") if detail else err


def cmd_fk(args: argparse.Namespace) -> int:
    """``kinegen fk``: forward kinematics of one actuator set (JSON) or a batch."""
    from .robot import KinematicsError

    if (args.actuators is None) == (args.input is None):
        raise UsageError("give one of --actuators Q or --input FILE ('-' for stdin)")
    prev = _floats(args.previous, 6, "--previous") if args.previous else None
    if args.input is not None:
        qs = _read_rows(args.input, 6, "d_1 d_2 d_3 theta_11 theta_21 theta_31")
        _warn_degrees(qs, ACTUATOR_NAMES, "--input")
        robot = _robot(args)
        _say(f"forward kinematics of {len(qs)} actuator sets")
        if args.track:  # a trajectory: each row starts from the row before
            results = []
            for q in qs:
                r = robot.fk(q, previous=prev, check=False)
                results.append(r)
                if int(np.ravel(r.status)[0]) == 0:
                    prev = np.asarray(r.value)
            value = np.stack([np.asarray(r.value, dtype=float) for r in results])
            status = [int(np.ravel(r.status)[0]) for r in results]
            cells = [_status_cells(r, 0) for r in results]
        else:
            r = robot.fk(qs, previous=prev, check=False)
            value = np.asarray(r.value, dtype=float)
            status = np.ravel(r.status).tolist()
            cells = [_status_cells(r, i) for i in range(len(qs))]
        ok = np.asarray(status) == 0
        safe = np.where(ok[:, None], value, robot.home)
        par = np.where(ok[:, None], robot.parasitic(safe), np.nan)
        tip = np.where(ok[:, None], robot.needle_tip(safe), np.nan)
        _progress.done()
        rows = []
        for i in range(len(qs)):
            row = dict(zip(POSE_NAMES, map(float, value[i]), strict=True))
            row |= dict(zip(PARASITIC_NAMES, map(float, par[i]), strict=True))
            row |= dict(zip(TIP, map(float, tip[i]), strict=True))
            rows.append(row | cells[i])
        columns = [*POSE_NAMES, *PARASITIC_NAMES, *TIP, "status", "leg", "message"]
        _write_rows(sys.stdout, args.format, columns, rows)
        return EXIT_OK if ok.all() else EXIT_KINEMATICS
    q = _floats(args.actuators, 6, "--actuators (d_1 d_2 d_3 theta_11 theta_21 theta_31)")
    _warn_degrees(q, ACTUATOR_NAMES, "--actuators")
    robot = _robot(args)
    try:
        pose = robot.fk(q, previous=prev)
    except KinematicsError as err:
        raise _detailed(err, _limit_detail(robot, err, q=q)) from None
    out = {
        "actuators": q.tolist(),
        "pose": pose.tolist(),
        "names": list(POSE_NAMES),
        "parasitic": dict(zip(PARASITIC_NAMES, robot.parasitic(pose).tolist(), strict=True)),
        "needle_tip": robot.needle_tip(pose).tolist(),
    }
    print(json.dumps(out, indent=2))
    return EXIT_OK


# ------------------------------------------------------------------------- parser
def parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The ``kinegen`` argument parser (its subcommands, their options).

    Only the module of the subcommand named in ``argv`` (plan, simulate, workspace) is
    imported, so that a command's first output is not held up by CasADi or matplotlib
    imports it does not need; ``argv=None`` imports them all (for --help of each).
    """

    p = _Parser(
        prog="kinegen",
        description=__doc__.splitlines()[0],
        epilog="exit status: 0 ok, 1 kinematics failure, 2 bad geometry, 3 a check failed, "
        "4 output refused or file error, 64 usage error, 130 interrupted",
    )
    p.add_argument("--version", action="version", version=f"kinegen {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def add(name: str, func: Any, help_: str) -> argparse.ArgumentParser:
        s = sub.add_parser(name, help=help_, description=help_)
        s.add_argument("--geometry", help="geometry TOML file (default: the paper's Table I)")
        s.add_argument("-q", "--quiet", action="store_true", help="no progress lines on stderr")
        s.set_defaults(func=func)
        return s

    g = add("generate", cmd_generate, "regenerate the backends into ./generated/<name>/")
    g.add_argument("--out", help="output root (default: ./generated of the working directory)")
    g.add_argument(
        "--backend",
        action="append",
        choices=list(BACKEND_NAMES),
        help="only this backend (repeat for several; default: all)",
    )
    g.add_argument(
        "--force",
        action="store_true",
        help="regenerate even if up to date, and replace another geometry's output",
    )
    b = add("build", cmd_build, "generate, cross-check every backend, report")
    b.add_argument("--out", help="output root (default: ./generated of the working directory)")
    b.add_argument("--samples", type=int, default=10000, help="random poses per check")
    b.add_argument("--json", action="store_true", help="print the report as one JSON object")
    batch = "a CSV (6 numbers a line, optional header) or .npy (m, 6) file, '-' for stdin"
    fmt = "batch output: csv (a header, then a row per input row) or jsonl (a JSON object a line)"
    i = add("ik", cmd_ik, "inverse kinematics of one pose (JSON) or a batch (CSV/JSON lines)")
    i.add_argument("--pose", help="p_x p_y phi q_z psi_x psi_y (mm, rad)")
    i.add_argument("--input", help=f"poses: {batch}")
    i.add_argument("--format", choices=["csv", "jsonl"], default="csv", help=fmt)
    f = add("fk", cmd_fk, "forward kinematics of one actuator set (JSON) or a batch")
    f.add_argument("--actuators", help="d_1 d_2 d_3 theta_11 theta_21 theta_31 (mm, rad)")
    f.add_argument("--input", help=f"actuator sets: {batch}")
    f.add_argument("--format", choices=["csv", "jsonl"], default="csv", help=fmt)
    f.add_argument("--previous", help="previous pose: pick the solution nearest to it")
    f.add_argument(
        "--track",
        action="store_true",
        help="batch: each row's previous pose is the row before's (a trajectory)",
    )
    wanted = None if argv is None else [a for a in argv if not a.startswith("-")][:1]
    for name, (module, help_) in EXTERNAL.items():
        s = add(name, None, help_)
        if wanted is not None and wanted != [name]:
            s.set_defaults(func=_not_loaded)
            continue
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError:
            continue
        mod.add_arguments(s)
        s.set_defaults(func=mod.run)
        if any(a.dest == "out" for a in s._actions):
            s.set_defaults(out=None)  # resolved per geometry: out/<command>/<name>
    return p


def _not_loaded(args: argparse.Namespace) -> int:  # pragma: no cover - never chosen
    raise UsageError("internal: the subcommand's module was not loaded")


def _default_out(args: argparse.Namespace) -> None:
    """simulate/workspace/plan without --out write to out/<command>/<geometry name>."""
    if args.command in EXTERNAL and getattr(args, "out", "") is None:
        name = geometry_or_default(args.geometry).name
        args.out = os.path.join("out", args.command, name)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``kinegen`` with ``argv`` (default: sys.argv[1:]); returns the exit status."""
    from .render import OutputError
    from .robot import KinematicsError

    try:
        argv = sys.argv[1:] if argv is None else list(argv)
        args = parser(argv).parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) and usage errors (EXIT_USAGE)
        return int(exc.code or 0)
    _progress.enable(sys.stderr.isatty() and not getattr(args, "quiet", False))
    if args.func is None:
        print(f"kinegen {args.command}: not available in this installation", file=sys.stderr)
        return EXIT_USAGE
    try:
        _default_out(args)
        if args.command in EXTERNAL:
            _say(f"{args.command}: {EXTERNAL[args.command][1]}")
        code = args.func(args)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        # The reader went away (``| head``): stop quietly; silence the final flush.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_OK
    except KeyboardInterrupt:
        print("\nkinegen: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except GeometryError as err:
        print(f"kinegen: geometry error: {err}", file=sys.stderr)
        return EXIT_GEOMETRY
    except (KinematicsError, _DetailedError) as err:
        print(f"kinegen: {err}", file=sys.stderr)
        return EXIT_KINEMATICS
    except UsageError as err:
        print(f"kinegen {args.command}: {err}", file=sys.stderr)
        return EXIT_USAGE
    except OutputError as err:
        print(f"kinegen: {err}", file=sys.stderr)
        return EXIT_OUTPUT
    except OSError as err:
        print(f"kinegen: {err}", file=sys.stderr)
        return EXIT_OUTPUT
    except ValueError as err:  # a bad argument value found by a subcommand
        if type(err).__name__ == "PlanningError":
            print(f"kinegen: {err}", file=sys.stderr)
            return EXIT_KINEMATICS
        print(f"kinegen {args.command}: {err}", file=sys.stderr)
        return EXIT_USAGE
    finally:
        _progress.done()


if __name__ == "__main__":
    sys.exit(main())
