"""``kinegen calibrate``: kinematic calibration from tracker data (docs/calibration.md).

Two uses:

- ``--measurements M.csv --out CALIBRATED.toml [--name N] [--tracker-frame] [--report DIR]``
  identifies the geometry (and the tracker -> {s} transform) from encoder readings and
  measured needle tips, writes the calibrated geometry file and a report;
- ``--suggest-poses N --out poses.csv`` designs N measurement poses inside every limit
  that maximise the observability index O1.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from .fit import TRACKER_NAMES, calibrate, suggest_poses
from .identify import RCOND
from .io import geometry_text, read_measurements, write_measurements
from .model import (
    CalibrationError,
    CalibrationFailure,
    CheckFailed,
    Model,
    Parameter,
    parameter_table,
)

__all__ = [
    "CalibrationError",
    "CalibrationFailure",
    "CheckFailed",
    "Model",
    "Parameter",
    "calibrate",
    "calibrated_symbols",
    "geometry_text",
    "parameter_table",
    "read_measurements",
    "suggest_poses",
    "write_measurements",
]

CHECK_TOL_MM = 1e-6


def calibrated_symbols(model, p):
    """{symbol name: value} of the calibrated per-leg derivation symbols."""
    return dict(zip(model.symbol_names, model.symbols(p).tolist(), strict=True))


def theta_offsets(model, p):
    """The identified encoder zero offsets of theta_11..theta_31 (rad)."""
    s = calibrated_symbols(model, p)
    return np.array([s[f"o_{i}"] for i in (1, 2, 3)])


def check_regenerated(geometry, model, p, q, x_nom, out_root=None):
    """Max |tip| difference (mm) between the model and the regenerated robot of geometry.

    The calibrated file carries the identified encoder zeros (top.active_angle_zero_deg),
    so the regenerated robot takes the same readings. Raises CalibrationError where the
    regenerated robot's FK refuses a row.
    """
    from kinegen.robot import Robot, load_numpy_module

    robot = Robot(geometry, load_numpy_module(geometry, out_root))
    r = robot.fk(np.asarray(q, float), check=False)
    bad = np.flatnonzero(np.asarray(r.status) != 0)
    if bad.size:
        raise CheckFailed(
            f"row {bad[0] + 1}: the regenerated calibrated robot's FK refuses this pose "
            f"(status {int(r.status[bad[0]])}); {bad.size} row(s) in all"
        )
    x = model.fk(x_nom, q, p)
    tip = model.tool(x, q, p)[:, :3]
    return float(np.abs(robot.needle_tip(r.value) - tip).max())


def _holdout_rows(n, fraction, seed):
    if not 0.0 <= fraction < 1.0:
        raise CalibrationError(f"--holdout must be in [0, 1), got {fraction}")
    k = int(round(fraction * n))
    return np.sort(np.random.default_rng(seed).choice(n, size=k, replace=False))


def parameter_rows(cal):
    pr = cal.problem
    table = pr.model.parameters
    out = []
    for j, name in enumerate(pr.names):
        if j < len(table):
            prm = table[j]
            kind, path, note = prm.kind, prm.path, prm.note
            unit = prm.unit
        else:
            kind = "angle" if name in TRACKER_NAMES[:3] else "length"
            path, note, unit = None, "tracker -> {s} transform", "deg" if kind == "angle" else "mm"
        f = math.degrees if kind == "angle" else float
        out.append(
            {
                "name": name,
                "path": path,
                "unit": unit,
                "change": f(cal.theta[j]),
                "std": f(cal.std[j]),
                "note": note,
            }
        )
    return out


def _metrics(m):
    return {k: m[k] for k in ("rows", "parameters", "rank", "condition_number", "O1", "O4")}


def _json_numbers(a):
    """A float array as a JSON list: null where a row has no value (NaN is not JSON)."""
    return [None if not math.isfinite(v) else float(v) for v in np.asarray(a, float)]


def write_report(cal, report_dir, extra):
    """report.txt, report.json and residuals.png in report_dir."""
    d = Path(report_dir)
    d.mkdir(parents=True, exist_ok=True)
    rows = parameter_rows(cal)
    data = {
        **extra,
        "errors_mm": cal.errors,
        "identifiability_start": _metrics(cal.start),
        "identifiability_final": _metrics(cal.final),
        "singular_values": cal.start["singular_values"],
        "held_at_nominal": [h["text"] for h in cal.held],
        "held_terms": [h["terms"] for h in cal.held],
        "noise_estimate_mm": cal.sigma_noise,
        "parameters": rows,
        "fit_rows": (cal.fit_rows + 1).tolist(),
        "holdout_rows": (cal.holdout_rows + 1).tolist(),
        "dropped_rows": (cal.dropped_rows + 1).tolist(),
        "per_pose_error_before_mm": _json_numbers(cal.per_pose_before),
        "per_pose_error_after_mm": _json_numbers(cal.per_pose_after),
        "least_squares": {"nfev": cal.nfev, "message": cal.message},
    }
    (d / "report.json").write_text(json.dumps(data, indent=2) + "\n")
    text = format_report(data)
    (d / "report.txt").write_text(text + "\n")
    _plot(cal, d / "residuals.png")
    return text


def format_report(data):
    e = data["errors_mm"]
    lines = [
        f"Calibration of {data['nominal']} -> {data['calibrated']} ({data['out']})",
        f"measurements: {data['measurements']}, {data['poses']} poses "
        f"({len(data['fit_rows'])} fitted, {len(data['holdout_rows'])} held out), "
        f"{'tip and axis' if data['axis'] else 'tip only'}, "
        f"tracker frame {'identified' if data['tracker_frame'] else 'is {s}'}",
        "",
        "tool tip error [mm]        RMS        max",
    ]
    if data.get("dropped_rows"):
        lines[2:2] = [
            f"left out: rows {', '.join(map(str, data['dropped_rows']))} (the fitted geometry "
            "has no assembly there near the nominal one: a pose measured past a fold of the "
            "FK, or a wrong row)",
        ]
    for key, label in (
        ("fit_before", "fitted, before"),
        ("fit_after", "fitted, after"),
        ("holdout_before", "held out, before"),
        ("holdout_after", "held out, after"),
    ):
        if key in e:
            lines.append(f"  {label:<20} {e[key]['rms_mm']:10.4f} {e[key]['max_mm']:10.4f}")
    s = data["identifiability_start"]
    lines += [
        f"noise estimate (residual RMS per coordinate): {data['noise_estimate_mm']:.4f} mm",
        "",
        f"identifiability (scaled Jacobian, {s['rows']} rows x {s['parameters']} parameters): "
        f"rank {s['rank']}, condition number {s['condition_number']:.4g}, "
        f"O1 {s['O1']:.4g}, O4 {s['O4']:.4g}",
    ]
    if data["held_at_nominal"]:
        lines.append(
            f"held at nominal ({len(data['held_at_nominal'])} combinations the "
            "measurements cannot see, scaled units):"
        )
        lines += [f"  {t}" for t in data["held_at_nominal"]]
    lines += ["", f"{'parameter':<16} {'change':>12} {'std':>10}  unit  file key"]
    for r in data["parameters"]:
        lines.append(
            f"{r['name']:<16} {r['change']:12.5f} {r['std']:10.5f}  {r['unit']:<4}  "
            f"{r['path'] or '(not in file) ' + r['note']}"
        )
    if "regenerated_check_mm" in data:
        lines.append(
            f"\nregenerated calibrated robot vs model: max tip difference "
            f"{data['regenerated_check_mm']:.3g} mm"
        )
    return "\n".join(lines)


def _plot(cal, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(cal.per_pose_before)
    idx = np.arange(1, n + 1)
    fig, ax = plt.subplots(figsize=(max(6, n * 0.12), 4))
    ax.bar(idx - 0.2, cal.per_pose_before, 0.4, label="before (nominal)")
    ax.bar(idx + 0.2, cal.per_pose_after, 0.4, label="after (calibrated)")
    for k, row in enumerate(cal.holdout_rows):
        ax.axvspan(
            row + 0.5, row + 1.5, color="0.85", zorder=0, label="held out" if k == 0 else None
        )
    ax.set_yscale("log")
    ax.set_xlabel("pose (row)")
    ax.set_ylabel("tool tip error [mm]")
    ax.set_title("Tool tip residual per pose")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run_calibration(
    geometry,
    measurements,
    out,
    name=None,
    tracker=False,
    report=None,
    holdout=0.2,
    seed=0,
    rcond=RCOND,
    check=True,
    robot=None,
    regen_root=None,
):
    """The whole ``kinegen calibrate --measurements`` job; returns the report data.

    check: regenerate the calibrated geometry's NumPy module (into regen_root, default the
    user cache) and compare its FK with the calibration model before writing the file.
    """
    from kinegen import progress
    from kinegen.geometry import geometry_from_dict
    from kinegen.robot import Robot

    t0 = time.time()
    q, tip, axis = read_measurements(measurements)
    progress.say("loading the nominal robot and the calibration model")
    robot = Robot(geometry) if robot is None else robot
    model = Model(geometry)
    hold = _holdout_rows(len(q), holdout, seed)
    progress.say(f"fitting {model.n + (6 if tracker else 0)} parameters to {len(q)} poses")
    cal = calibrate(model, robot, q, tip, axis, tracker, rcond, hold)
    p = cal.theta[: model.n]
    name = name or f"{geometry.name}_calibrated"
    offsets = theta_offsets(model, p)
    which = "holdout_after" if "holdout_after" in cal.errors else "fit_after"
    label = "held-out" if which == "holdout_after" else "fitted"
    comments = [
        f"kinegen calibrate: {geometry.name} calibrated from {measurements}",
        f"{label} tip error after calibration {cal.errors[which]['rms_mm']:.4f} mm RMS",
        "encoder zeros of theta_11, theta_21, theta_31 (theta = reading + zero) are in "
        "top.active_angle_zero_deg",
        "slider zero offsets are written into bottom.slider_reference along the rail",
    ]
    text = geometry_text(geometry, calibrated_symbols(model, p), name, comments)
    import tomllib

    calibrated = geometry_from_dict(tomllib.loads(text), str(out), "")
    data = {
        "nominal": geometry.name,
        "calibrated": name,
        "out": str(out),
        "measurements": str(measurements),
        "poses": int(len(q)),
        "axis": axis is not None,
        "tracker_frame": bool(tracker),
        "theta_zero_offsets_deg": [math.degrees(o) for o in offsets],
    }
    if tracker:
        _, r, t, _ = cal.problem.split(cal.theta)
        data["tracker_to_s"] = {"rotation": r.tolist(), "translation_mm": t.tolist()}
    if check:
        progress.say("regenerating the calibrated robot to check it")
        kept = np.setdiff1d(np.arange(len(q)), cal.dropped_rows)  # rows the fit could assemble
        q_kept = q[kept]
        diff = check_regenerated(
            calibrated, model, p, q_kept, model.start(robot, q_kept), regen_root
        )
        data["regenerated_check_mm"] = diff
        if not diff < CHECK_TOL_MM:
            raise CheckFailed(
                f"the regenerated robot of the calibrated geometry disagrees with the "
                f"calibration model by {diff:.3g} mm (tolerance {CHECK_TOL_MM} mm); "
                f"nothing written"
            )
    progress.done()
    Path(out).write_text(text)
    data["seconds"] = round(time.time() - t0, 2)
    data["text"] = (
        write_report(cal, report, data)
        if report
        else format_report({**data, **_report_fields(cal)})
    )
    data["calibration"] = cal
    return data


def _report_fields(cal):
    return {
        "errors_mm": cal.errors,
        "identifiability_start": _metrics(cal.start),
        "held_at_nominal": [h["text"] for h in cal.held],
        "noise_estimate_mm": cal.sigma_noise,
        "parameters": parameter_rows(cal),
        "fit_rows": cal.fit_rows.tolist(),
        "holdout_rows": cal.holdout_rows.tolist(),
        "dropped_rows": (cal.dropped_rows + 1).tolist(),
    }


def add_arguments(parser):
    parser.add_argument("--measurements", help="CSV of encoder readings and measured tips")
    parser.add_argument(
        "--out", required=True, help="calibrated geometry TOML (or, with --suggest-poses, a CSV)"
    )
    parser.add_argument(
        "--name", help="name of the calibrated geometry (default: <nominal>_calibrated)"
    )
    parser.add_argument(
        "--tracker-frame",
        action="store_true",
        help="measurements are in the tracker's frame: identify tracker -> {s} too",
    )
    parser.add_argument("--report", help="folder for report.txt, report.json, residuals.png")
    parser.add_argument(
        "--holdout", type=float, default=0.2, help="fraction of poses kept out of the fit (0.2)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the hold-out split / design")
    parser.add_argument(
        "--rcond", type=float, default=RCOND, help=f"relative singular value cut ({RCOND:g})"
    )
    parser.add_argument(
        "--no-check", action="store_true", help="skip the check against the regenerated robot"
    )
    parser.add_argument("--suggest-poses", type=int, metavar="N", help="design N poses instead")
    parser.add_argument(
        "--candidates", type=int, default=2000, help="candidate poses for --suggest-poses"
    )
    parser.add_argument(
        "--with-axis", action="store_true", help="--suggest-poses: the tracker measures the axis"
    )


def run(args):
    from kinegen.geometry import geometry_or_default
    from kinegen.robot import Robot

    geometry = geometry_or_default(args.geometry)
    if args.suggest_poses is not None:
        if args.measurements:
            raise CalibrationError("--suggest-poses and --measurements exclude each other")
        robot = Robot(geometry)
        poses, q, rep = suggest_poses(
            Model(geometry),
            robot,
            args.suggest_poses,
            np.random.default_rng(args.seed),
            args.candidates,
            args.with_axis,
            args.tracker_frame,
            args.rcond,
        )
        write_measurements(args.out, q, None, None, poses)
        print(json.dumps(rep, indent=2))
        print(f"{len(q)} poses written to {args.out}")
        return 0
    if not args.measurements:
        raise CalibrationError("kinegen calibrate needs --measurements (or --suggest-poses N)")
    from kinegen.names import EXIT_CHECK_FAILED, EXIT_KINEMATICS

    try:
        data = _run_from_args(geometry, args)
    except CheckFailed as err:
        print(f"kinegen calibrate: check failed: {err}", file=sys.stderr)
        return EXIT_CHECK_FAILED
    except CalibrationFailure as err:
        print(f"kinegen calibrate: {err}", file=sys.stderr)
        return EXIT_KINEMATICS
    print(data["text"])
    print(f"calibrated geometry written to {args.out} in {data['seconds']} s")
    return 0


def _run_from_args(geometry, args):
    return run_calibration(
        geometry,
        args.measurements,
        args.out,
        args.name,
        args.tracker_frame,
        args.report,
        args.holdout,
        args.seed,
        args.rcond,
        not args.no_check,
    )
