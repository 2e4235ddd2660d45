"""The paper's simulation experiments (Sec. IV, Figs. 6 and 7), reproduced and extended.

Each experiment: a commanded pose trajectory (kinegen.trajectories) -> IK to the six
actuators -> (optionally) what the encoders read (kinegen.encoders) -> FK from the
previous recovered state, step by step at 1 kHz, back to the pose -> errors against
the command. Also: a trajectory that runs into a bottom type-II singularity, to show
how the errors grow there instead of hiding it.

``report(robot, out_dir)`` runs everything, writes PNGs and returns a dict of numbers;
``kinegen simulate`` is the command line around it.
"""

import json
import math
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from . import trajectories as tr
from .encoders import POSE_UNITS, EncoderModel, workspace_sensitivity
from .names import POSE_NAMES
from .status import CODE, STATUS

STATUS_NAMES = [name for name, _ in STATUS]

# The paper's mean tracking errors (Sec. IV): mm for lengths, deg for angles.
PAPER = {"p_x": 0.322, "p_y": 0.187, "phi": 0.393, "q_z": 0.0024, "psi_x": 0.008, "psi_y": 0.0046}
ANGLES = np.array([False, False, True, False, True, True])
OK = CODE["OK"]
SINGULAR_PHI = math.radians(-45.0)  # default geometry: det A = 0 crosses y = 0 at x = -52 mm


# ---------------------------------------------------------------- tracking
def _previous(start, value, ok):
    """previous[k] = the last recovered pose before step k that succeeded, else start."""
    n = len(value)
    idx = np.where(ok, np.arange(n), -1)
    last = np.maximum.accumulate(idx)  # last OK index at or before k
    prev_idx = np.concatenate([[-1], last[:-1]])
    prev = np.where(prev_idx[:, None] >= 0, value[np.maximum(prev_idx, 0)], start)
    return prev


def track_sequential(robot, q, start):
    """FK step by step from the previous recovered state: the literal controller loop.

    pose_k = FK(q_k, previous = pose_{k-1}), pose_{-1} = start; a failed step keeps
    the last good pose as the next step's previous. Slow (one call per sample); the
    reference that ``track`` is tested against.
    """
    value = np.full(q.shape, np.nan)
    status = np.zeros(len(q), dtype=np.int64)
    prev = np.asarray(start, dtype=float)
    for k in range(len(q)):
        r = robot.fk(q[k], previous=prev, check=False)
        value[k], status[k] = r.value, r.status
        if r.status == OK:
            prev = r.value
    return value, status


def track(robot, q, start, max_passes=12, tol=1e-10):
    """The same recursion as ``track_sequential``, solved as a fixed point in batches.

    FK depends on the previous state only through the choice among the bottom's
    assembly modes and the top's Newton seed, so: guess every step's previous (the
    working-mode FK), solve all steps at once, shift the results by one step to get
    the next guess, and repeat until no recovered pose changes by more than ``tol``.
    A fixed point satisfies the recursion exactly, whatever the guess; if none is
    reached in ``max_passes`` the literal loop runs instead. Returns
    (pose (N, 6), status (N,), info dict with passes and method).
    """
    q = np.asarray(q, dtype=float)
    start = np.asarray(start, dtype=float)
    guess = robot.fk(q, check=False)
    value, ok = guess.value, guess.status == OK
    for passes in range(1, max_passes + 1):
        r = robot.fk(q, previous=_previous(start, value, ok), check=False)
        new_ok = r.status == OK
        same_ok = np.array_equal(new_ok, ok)
        change = np.abs(np.where(new_ok[:, None], r.value - value, 0.0)).max(initial=0.0)
        value, ok, status = r.value, new_ok, r.status
        if same_ok and change <= tol:
            return value, status, {"passes": passes, "method": "fixed point"}
    value, status = track_sequential(robot, q, start)
    return value, status, {"passes": max_passes, "method": "sequential (no fixed point)"}


# ---------------------------------------------------------------- errors
def pose_errors(robot, commanded, recovered):
    """Per-coordinate errors (N, 6) in mm and deg, and the needle-tip error (N,) in mm."""
    err = recovered - commanded
    err[:, ANGLES] = np.degrees((err[:, ANGLES] + math.pi) % (2 * math.pi) - math.pi)
    # Rows whose FK failed are NaN: their tip error is NaN too (counted as failures).
    tip_rec = robot.needle_tip(recovered, nan_rows=True)
    tip = np.linalg.norm(tip_rec - robot.needle_tip(commanded, nan_rows=True), axis=-1)
    return np.abs(err), tip


def summarize(err, tip, columns):
    """{name: {mean, max}} over the rows of ``err`` (N, 6) for the named columns."""
    out = {}
    for name in columns:
        col = err[:, POSE_NAMES.index(name)]
        out[name] = {"mean": float(np.nanmean(col)), "max": float(np.nanmax(col))}
    out["tip"] = {"mean": float(np.nanmean(tip)), "max": float(np.nanmax(tip))}
    return out


def run_trajectory(robot, traj, encoder=None, rng=None):
    """IK -> (encoders) -> FK from the previous state, for one trajectory.

    Returns a dict: q (commanded actuators), q_read, recovered, status, err (N, 6) in
    mm/deg, tip (N,), the working-mode-FK result for comparison, and tracking info.
    """
    q = robot.ik(traj.pose)  # raises, naming the row and the limit, if unreachable
    q_read = encoder.read(q, rng) if encoder is not None else q
    recovered, status, info = track(robot, q_read, traj.pose[0])
    err, tip = pose_errors(robot, traj.pose, recovered)
    plain = robot.fk(q_read, check=False)  # FK without the previous state
    return {
        "traj": traj,
        "q": q,
        "q_read": q_read,
        "recovered": recovered,
        "status": status,
        "err": err,
        "tip": tip,
        "plain": plain,
        "info": info,
    }


# ---------------------------------------------------------------- singularity
def raw_sliders(robot, pose3):
    """Bottom IK without the working-mode check: the rule-1 root of Eqs. 3-5 (..., 3).

    NaN where a rod cannot reach its rail. Past det A = 0 this is the actuator set a
    planner that ignored the mode would command (robot.ik says WRONG_MODE there).
    """
    proj, disc = robot.kin.bottom_ik_terms(np.asarray(pose3, dtype=float))
    with np.errstate(invalid="ignore"):
        return proj - robot.kin.ROD_SIDES * np.sqrt(disc)


def _bottom_det(robot, x, y, phi):
    """det A (bottom type II) at (x, y, phi), on the rule-1 IK root."""
    pose = np.array([x, y, phi])
    d = raw_sliders(robot, pose)
    if not np.isfinite(d).all():
        return math.nan
    return float(robot.kin.bottom_mode_terms(d, pose)[1][0])


def bottom_singular_x(robot, y=0.0, phi=SINGULAR_PHI, x0=0.0, x1=-60.0):
    """x where det A (bottom type II) changes sign on the line (x, y, phi), x0 -> x1."""
    return brentq(lambda x: _bottom_det(robot, x, y, phi), x0, x1, xtol=1e-12)


def singular_experiment(robot, encoder, rate=tr.RATE, phi=SINGULAR_PHI, stop=0.01):
    """A bottom trajectory x: home p_x -> x* + stop at home p_y and fixed phi: det A -> 0.

    Reports, against the distance to the singular x*, the normalized det A, the
    conditioning of the bottom J_pose, the exact IK/FK error and the encoder error.
    """
    start = robot.home  # from home's (p_x, p_y), turned to phi, along -x_s
    start[2] = phi
    x_star = bottom_singular_x(robot, start[1], phi, start[0], start[0] - 60.0)
    goal = start.copy()
    goal[0] = x_star + stop
    t, pose = tr.segment(start, goal, 3.0, rate)
    traj = tr.Trajectory("singular", t, pose, np.full(len(t), "singular"), "toward det A = 0")
    exact = run_trajectory(robot, traj)
    noisy = run_trajectory(robot, traj, encoder)
    _, _, dets = robot.jacobian(exact["q"], pose)
    home_q = robot.ik(robot.home)
    home_det = robot.jacobian(home_q, robot.home)[2][0]
    j_pose = robot.jacobian(exact["q"], pose)[0][:, :3, :3]
    return {
        "traj": traj,
        "x_star": x_star,
        "y": float(start[1]),
        "phi": phi,
        "distance": pose[:, 0] - x_star,
        "det_ratio": dets[:, 0] / home_det,
        "cond": np.linalg.cond(_scale_bottom(robot) @ j_pose),
        "exact": exact,
        "noisy": noisy,
    }


def _scale_bottom(robot):
    """Rows of the bottom J_pose in mm: the angle row times |b| (docs/conventions.md's metric)."""
    return np.diag([1.0, 1.0, robot.kin.METRIC_B])


def crossing_experiment(robot, rate=tr.RATE, phi=SINGULAR_PHI, beyond=5.0):
    """Command a trajectory through the singular x* and report what FK recovers.

    Past x* the commanded pose is still an IK solution, but in the other assembly
    mode (det A has changed sign): the working-mode FK must refuse it, and the
    nearest-previous FK shows which branch a controller would follow.
    """
    start = robot.home  # from home's (p_x, p_y), turned to phi, along -x_s
    start[2] = phi
    x_star = bottom_singular_x(robot, start[1], phi, start[0], start[0] - 60.0)
    goal = start.copy()
    goal[0] = x_star - beyond
    t, pose = tr.segment(start, goal, 3.0, rate)
    q = robot.ik(pose, check=False)
    past = pose[:, 0] < x_star
    q_raw = np.tile(robot.ik(start), (len(t), 1))  # the top stays at home
    q_raw[:, :3] = raw_sliders(robot, pose[:, :3])  # what a mode-blind planner commands
    recovered, status, _ = track(robot, q_raw, pose[0])
    err = np.abs(recovered - pose).max(-1)
    plain = robot.fk(q_raw, check=False)
    same = np.abs(plain.value - recovered).max(-1) < 1e-9
    return {
        "x_star": x_star,
        "beyond": beyond,
        "samples": len(t),
        "past": int(past.sum()),
        "ik_wrong_mode_past": int((q.status[past] == CODE["WRONG_MODE"]).sum()),
        "max_err_before": float(err[~past].max()),
        "max_err_past": float(np.nanmax(err[past])) if past.any() else math.nan,
        "tracked_equals_working_mode_past": int(same[past].sum()),
        "failed_steps": int((status != OK).sum()),
    }


# ---------------------------------------------------------------- report
def _fmt_err(value):
    return f"{value:.2e}"


def error_table(results):
    """Rows (coordinate, unit, paper mean, ours mean, ours max, encoder mean, encoder max)."""
    rows = []
    for name, key in [("p_x", "bottom"), ("p_y", "bottom"), ("phi", "bottom")] + [
        (n, "top") for n in ("q_z", "psi_x", "psi_y")
    ]:
        exact, enc = results[key]["exact"][name], results[key]["encoder"][name]
        unit = "deg" if ANGLES[POSE_NAMES.index(name)] else "mm"
        rows.append((name, unit, PAPER[name], exact["mean"], exact["max"], enc["mean"], enc["max"]))
    for key in ("bottom", "top"):
        exact, enc = results[key]["exact"]["tip"], results[key]["encoder"]["tip"]
        rows.append(
            (f"tip ({key})", "mm", None, exact["mean"], exact["max"], enc["mean"], enc["max"])
        )
    return rows


def markdown_table(rows):
    head = (
        "| coordinate | unit | paper mean | ours mean | ours max | encoders mean | encoders max |\n"
        "|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for name, unit, paper, *vals in rows:
        paper_s = "-" if paper is None else f"{paper:g}"
        lines.append(f"| {name} | {unit} | {paper_s} | " + " | ".join(map(_fmt_err, vals)) + " |")
    return head + "\n".join(lines) + "\n"


def _columns(key):
    return ("p_x", "p_y", "phi") if key == "bottom" else ("q_z", "psi_x", "psi_y")


def report(robot, out_dir, rate=tr.RATE, encoder=None, plots=True, singular=True, **_):
    """Run the experiments, write PNGs and summary.json into out_dir, return the numbers."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    encoder = encoder or EncoderModel()
    rng = np.random.default_rng(encoder.seed)
    results, runs = {}, {}
    for traj in tr.paper_experiments(robot, rate):
        exact = run_trajectory(robot, traj)
        enc = run_trajectory(robot, traj, encoder, rng)
        runs[traj.name] = (exact, enc)
        all_cols = POSE_NAMES
        results[traj.name] = {
            "doc": traj.doc,
            "samples": len(traj),
            "exact": summarize(exact["err"], exact["tip"], _columns(traj.name)),
            "exact_all": summarize(exact["err"], exact["tip"], all_cols),
            "encoder": summarize(enc["err"], enc["tip"], _columns(traj.name)),
            "failed_steps": int((exact["status"] != OK).sum() + (enc["status"] != OK).sum()),
            "tracking": exact["info"],
        }
    summary = {
        "rate_hz": rate,
        "encoder": encoder.describe(),
        "experiments": results,
        "table": error_table(results),
    }
    summary["sensitivity"] = workspace_sensitivity(robot, encoder)
    sing = None
    if singular:
        sing = singular_experiment(robot, encoder, rate)
        summary["singular"] = _singular_summary(sing)
        summary["crossing"] = crossing_experiment(robot, rate)
    if plots:
        from . import drawing  # matplotlib only when plotting

        summary["images"] = drawing.simulation_figures(robot, runs, sing, out)
    summary["failed"] = _failed(results)
    summary["seconds"] = round(time.perf_counter() - t0, 2)
    g = robot.geometry
    summary["geometry"] = {"name": g.name, "source": g.source, "sha256": g.sha256}
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=_jsonable))
    (out / "errors.md").write_text(markdown_table(summary["table"]))
    summary["text"] = format_summary(summary)  # what `kinegen build` prints
    return summary


def _failed(results, tol=1e-9):
    """True if a designed trajectory had a failed step or exact IK/FK missed by > tol."""
    for res in results.values():
        if res["failed_steps"] or res["exact_all"]["tip"]["max"] > tol:
            return True
        if any(v["max"] > tol for k, v in res["exact_all"].items() if k != "tip"):
            return True
    return False


def _singular_summary(sing):
    """The singular approach at a few distances from x*."""
    d = sing["distance"]
    rows = []
    for dist in (50.0, 10.0, 1.0, 0.1, 0.01):
        k = int(np.argmin(np.abs(d - dist)))
        rows.append(
            {
                "distance_mm": float(d[k]),
                "det_ratio": float(sing["det_ratio"][k]),
                "cond": float(sing["cond"][k]),
                "exact_err_mm": float(sing["exact"]["err"][k, :2].max()),
                "encoder_err_mm": float(_window_max(sing["noisy"]["err"][:, :2], k)),
                "encoder_err_deg": float(_window_max(sing["noisy"]["err"][:, 2:3], k)),
            }
        )
    # Near the fold a quantized reading can have no real assembly at all: count them.
    failed = sing["noisy"]["status"] != OK
    codes = sorted({STATUS_NAMES[c] for c in sing["noisy"]["status"][failed]})
    return {
        "x_star": sing["x_star"],
        "y": sing["y"],
        "phi_deg": math.degrees(sing["phi"]),
        "rows": rows,
        "encoder_failed_steps": int(failed.sum()),
        "encoder_failed_status": codes,
        "encoder_failed_within_mm": float(d[failed].max()) if failed.any() else None,
        "samples": len(d),
    }


def _window_max(err, k, half=10):
    """Max over samples k - half .. k + half that succeeded (NaN: the step failed)."""
    w = err[max(k - half, 0) : k + half + 1]
    return np.nanmax(w) if np.isfinite(w).any() else math.nan


def _jsonable(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)


# ---------------------------------------------------------------- command line
def add_arguments(parser):
    parser.add_argument(
        "--out", default=None, help="output folder (default: out/simulate/<geometry name>)"
    )
    parser.add_argument(
        "--rate", type=float, default=tr.RATE, help="sample rate in Hz (default 1000)"
    )
    parser.add_argument("--linear-um", type=float, default=1.0, help="slider encoder um/count")
    parser.add_argument("--rotary-bits", type=int, default=17, help="rotary encoder bits/rev")
    parser.add_argument("--noise", type=float, default=0.0, help="encoder noise, counts (1 sigma)")
    parser.add_argument("--seed", type=int, default=0, help="noise seed")
    parser.add_argument("--no-plots", action="store_true", help="numbers only")


def run(args):
    from .geometry import geometry_or_default
    from .robot import Robot

    if not args.rate > 0:
        raise ValueError(f"--rate must be positive, got {args.rate}")
    encoder = EncoderModel(args.linear_um * 1e-3, 2**args.rotary_bits, args.noise, args.seed)
    summary = report(
        Robot(geometry_or_default(args.geometry)),
        args.out,
        args.rate,
        encoder,
        plots=not args.no_plots,
    )
    print(summary["text"])
    print(f"written to {args.out}/ in {summary['seconds']} s")
    return 1 if summary["failed"] else 0


def format_summary(summary):
    """Plain-text report: the table, the singular approach."""
    lines = [f"Tracking at {summary['rate_hz']:g} Hz, encoders: {summary['encoder']}"]
    if summary.get("failed"):
        lines.append("FAILED: a designed trajectory lost a step or IK/FK missed by > 1e-9")
    for name, res in summary["experiments"].items():
        lines.append(
            f"  {name}: {res['doc']} ({res['samples']} samples, {res['tracking']['method']})"
        )
    lines.append(markdown_table(summary["table"]))
    sens = summary.get("sensitivity")
    if sens:
        lines.append(
            f"Worst-case change per encoder count (all six off by one count), over "
            f"{sens['samples']} reachable poses: home / median / 99th percentile / max"
        )
        for name, unit in POSE_UNITS + (("tip", "mm"),):
            v = sens[name]
            lines.append(
                f"  {name:6s} {v['home']:.2e} / {v['median']:.2e} / {v['p99']:.2e} / "
                f"{v['max']:.2e} {unit}"
            )
    if "singular" in summary:
        s = summary["singular"]
        lines.append(
            f"Bottom type-II singularity at x* = {s['x_star']:.4f} mm "
            f"(y = {s['y']:g} mm, phi = {s['phi_deg']:g} deg):"
        )
        for r in s["rows"]:
            lines.append(
                "  {distance_mm:8.3f} mm from x*: det/det_home {det_ratio:.2e}, cond {cond:.2e}, "
                "exact err {exact_err_mm:.1e} mm, encoder err {encoder_err_mm:.2e} mm "
                "{encoder_err_deg:.2e} deg".format(**r)
            )
        if s["encoder_failed_steps"]:
            lines.append(
                f"  with encoders, {s['encoder_failed_steps']} of {s['samples']} readings within "
                f"{s['encoder_failed_within_mm']:.2f} mm of x* have no solution "
                f"({', '.join(s['encoder_failed_status'])}): the tracker keeps the last good pose"
            )
        c = summary["crossing"]
        lines.append(
            f"  commanded {c['beyond']:g} mm past x* (IK says WRONG_MODE for "
            f"{c['ik_wrong_mode_past']} of {c['past']} samples past): FK from the previous state "
            f"error {c['max_err_before']:.1e} mm before x*, up to {c['max_err_past']:.3g} past it, "
            f"where it equals the working-mode FK in {c['tracked_equals_working_mode_past']} "
            f"of {c['past']} samples (it stays in the working mode)"
        )
    return "\n".join(lines)
