"""``kinegen tolerance``: the accuracy budget of a geometry (docs/calibration.md).

Per-parameter manufacturing tolerances in (a TOML file), the needle-tip error over the
workspace out: for encoder readings that the nominal robot's IK gives for a pose, the
real robot (its parameters off by delta) puts the tip elsewhere; the error is
tip(q, p0 + delta) - tip(q, p0).

- linearised: e = J delta with the identification Jacobian J (``calibration.Model``),
  delta drawn from the tolerance distribution; per pose the covariance J Sigma J^T;
- Monte Carlo: the same deltas through the exact kinematics (Newton on the loop
  closures of the perturbed robot), a smaller sample, to confirm the linear figure.

The poses are drawn uniformly inside every limit (``reference.sample_poses``).
"""

from __future__ import annotations

import json
import math
import time
import tomllib
from pathlib import Path

import numpy as np

from .calibration.model import LENGTH, CalibrationError, Model, parameter_table

DISTRIBUTIONS = ("uniform", "normal")
TOP_KEYS = {"distribution", "length_mm", "angle_deg", "parameters"}


class ToleranceError(ValueError):
    """A malformed tolerance file."""


def read_tolerances(path, parameters=None):
    """(per-parameter tolerance (n,) in mm / rad, distribution) from a tolerance TOML."""
    parameters = parameter_table() if parameters is None else parameters
    src = str(path)
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except FileNotFoundError:
        raise FileNotFoundError(f"{src}: tolerance file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ToleranceError(f"{src}: invalid TOML: {exc}") from None
    return tolerances_from_dict(data, src, parameters)


def _number(x, src, key, positive=False):
    if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
        raise ToleranceError(f"{src}: {key}: must be a finite number, got {x!r}")
    if x < 0 or (positive and x == 0):
        raise ToleranceError(f"{src}: {key}: must be {'> 0' if positive else '>= 0'}, got {x!r}")
    return float(x)


def tolerances_from_dict(data, src, parameters):
    for k in data:
        if k not in TOP_KEYS:
            raise ToleranceError(
                f"{src}: {k}: unknown key (expected one of: {', '.join(sorted(TOP_KEYS))})"
            )
    for k in ("length_mm", "angle_deg"):
        if k not in data:
            raise ToleranceError(f"{src}: {k}: missing key")
    dist = data.get("distribution", "uniform")
    if dist not in DISTRIBUTIONS:
        raise ToleranceError(
            f"{src}: distribution: must be one of {', '.join(DISTRIBUTIONS)}, got {dist!r}"
        )
    length = _number(data["length_mm"], src, "length_mm")
    angle = math.radians(_number(data["angle_deg"], src, "angle_deg"))
    tol = np.array([length if p.kind == LENGTH else angle for p in parameters])
    over = data.get("parameters", {})
    if not isinstance(over, dict):
        raise ToleranceError(f"{src}: parameters: must be a table of name = tolerance")
    names = [p.name for p in parameters]
    for k, v in over.items():
        if k not in names:
            raise ToleranceError(
                f"{src}: parameters.{k}: unknown parameter (expected one of: {', '.join(names)})"
            )
        j = names.index(k)
        v = _number(v, src, f"parameters.{k}")
        tol[j] = v if parameters[j].kind == LENGTH else math.radians(v)
    if not tol.any():
        raise ToleranceError(f"{src}: every tolerance is zero")
    return tol, dist


def draw(tol, dist, n, rng):
    """n parameter deviations (n, len(tol)): uniform in +-tol, or normal with sigma tol."""
    if dist == "uniform":
        return rng.uniform(-1.0, 1.0, (n, tol.size)) * tol
    return rng.normal(0.0, 1.0, (n, tol.size)) * tol


def std_of(tol, dist):
    return tol / math.sqrt(3.0) if dist == "uniform" else tol


MAX_COND = 100.0


def study(
    robot, tol, dist, n_poses=400, n_linear=2000, n_mc=100, seed=0, model=None, max_cond=MAX_COND
):
    """The tolerance study; returns a dict of figures (mm) and per-pose arrays.

    max_cond: poses whose scaled pose-Jacobian condition number (Robot.conditioning)
    exceeds it are left out: near a singularity the tip error of any tolerance grows
    without bound, and a tolerance budget is for the working workspace.
    """
    from .reference import sample_poses

    rng = np.random.default_rng(seed)
    model = Model(robot.geometry, parameter_table()) if model is None else model
    poses = sample_poses(robot, n_poses, rng, max_cond=max_cond)
    q = robot.ik(poses)
    x = model.start(robot, q)
    p0 = np.zeros(model.n)
    tip0 = model.tool(x, q, p0)[:, :3]
    jac = model.jacobian(x, q, p0)[:, :3]  # (K, 3, n)

    sig = std_of(tol, dist)
    cov = np.einsum("kij,j,klj->kil", jac, sig**2, jac)
    rms_pose = np.sqrt(np.trace(cov, axis1=1, axis2=2))
    deltas = draw(tol, dist, n_linear, rng)
    lin = np.linalg.norm(np.einsum("kij,sj->ski", jac, deltas), axis=-1)  # (S, K)
    p95_pose = np.percentile(lin, 95, axis=0)
    # share of each parameter in the mean squared error
    contrib = sig**2 * np.mean(np.sum(jac**2, axis=1), axis=0)
    share = contrib / contrib.sum()

    mc = np.full((n_mc, len(q)), np.nan)
    for s in range(n_mc):
        xs, ok = model.track(x, q, deltas[s])
        tips = model.tool(xs, q, deltas[s])[:, :3]
        mc[s, ok] = np.linalg.norm(tips[ok] - tip0[ok], axis=1)
    valid = np.isfinite(mc)
    if not valid.any():
        raise CalibrationError("the Monte Carlo perturbed robots never assembled")
    lin_paired = lin[:n_mc][valid]
    names = model.names
    order = np.argsort(-share)
    return {
        "poses": poses,
        "rms_pose": rms_pose,
        "p95_pose": p95_pose,
        "linear": {
            "p50_mm": float(np.percentile(lin, 50)),
            "p95_mm": float(np.percentile(lin, 95)),
            "p99_mm": float(np.percentile(lin, 99)),
            "rms_mm": float(np.sqrt(np.mean(lin**2))),
            "max_mm": float(lin.max()),
        },
        "monte_carlo": {
            "samples": int(n_mc),
            "p50_mm": float(np.percentile(mc[valid], 50)),
            "p95_mm": float(np.percentile(mc[valid], 95)),
            "p99_mm": float(np.percentile(mc[valid], 99)),
            "rms_mm": float(np.sqrt(np.mean(mc[valid] ** 2))),
            "max_mm": float(mc[valid].max()),
            "linear_paired_p95_mm": float(np.percentile(lin_paired, 95)),
            "not_assembled": int((~valid).sum()),
        },
        "dominant": [
            {"name": names[j], "share": float(share[j]), "tolerance": _display(model, j, tol[j])}
            for j in order
        ],
        "distribution": dist,
        "n_poses": int(len(q)),
        "n_linear": int(n_linear),
        "max_cond": max_cond,
    }


def _display(model, j, v):
    return float(v if model.parameters[j].kind == LENGTH else math.degrees(v))


def plot_map(res, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    order = np.argsort(res["p95_pose"])  # the worst poses drawn last, on top
    poses, val = res["poses"][order], res["p95_pose"][order]
    norm = LogNorm(vmin=max(val.min(), 1e-6), vmax=val.max())
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5), constrained_layout=True)
    panels = (
        (poses[:, 0], poses[:, 1], "p_x [mm]", "p_y [mm]"),
        (np.degrees(poses[:, 4]), np.degrees(poses[:, 5]), "psi_x [deg]", "psi_y [deg]"),
        (np.degrees(poses[:, 2]), poses[:, 3], "phi [deg]", "q_z [mm]"),
    )
    for a, (u, v, xl, yl) in zip(ax, panels, strict=True):
        sc = a.scatter(u, v, c=val, s=12, cmap="viridis", norm=norm)
        a.set_xlabel(xl)
        a.set_ylabel(yl)
    fig.colorbar(sc, ax=ax, label="tip error, 95th percentile [mm] (log scale)")
    fig.suptitle("Needle-tip error over the workspace (linearised, per pose)")
    fig.savefig(path, dpi=100)
    plt.close(fig)


def format_study(res, top=8):
    lin, mc = res["linear"], res["monte_carlo"]
    lines = [
        f"Needle-tip error, {res['n_poses']} poses inside every limit, tolerances "
        f"{res['distribution']}, pose-Jacobian condition number < {res['max_cond']:g}",
        f"{'':<24}{'p50':>9}{'p95':>9}{'p99':>9}{'RMS':>9}{'max':>9}  [mm]",
        f"{'linearised':<24}"
        + "".join(f"{lin[k]:9.4f}" for k in ("p50_mm", "p95_mm", "p99_mm", "rms_mm", "max_mm")),
        f"{'Monte Carlo (exact)':<24}"
        + "".join(f"{mc[k]:9.4f}" for k in ("p50_mm", "p95_mm", "p99_mm", "rms_mm", "max_mm")),
        f"(Monte Carlo: {mc['samples']} parameter sets; the linearised p95 of the same "
        f"sets is {mc['linear_paired_p95_mm']:.4f} mm; {mc['not_assembled']} pose/set pairs "
        "did not assemble)",
        "",
        "dominant parameters (share of the mean squared tip error):",
    ]
    for d in res["dominant"][:top]:
        lines.append(f"  {d['name']:<16} {100 * d['share']:6.2f} %  (tolerance {d['tolerance']:g})")
    return "\n".join(lines)


def add_arguments(parser):
    parser.add_argument("--tolerances", required=True, help="tolerance TOML (docs/calibration.md)")
    parser.add_argument("--out", help="folder (default: out/tolerance/<geometry name>)")
    parser.add_argument("--poses", type=int, default=400, help="workspace poses (400)")
    parser.add_argument("--samples", type=int, default=2000, help="linearised samples (2000)")
    parser.add_argument("--mc", type=int, default=100, help="Monte Carlo parameter sets (100)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--max-cond",
        type=float,
        default=MAX_COND,
        help=f"leave out poses whose conditioning exceeds this ({MAX_COND:g})",
    )
    parser.add_argument("--no-plots", action="store_true", help="numbers only")


def run(args):
    from .geometry import geometry_or_default
    from .robot import Robot

    for k in ("poses", "samples", "mc"):
        if getattr(args, k) < 1:
            raise ToleranceError(f"--{k} must be a positive count, got {getattr(args, k)}")
    from . import progress

    t0 = time.time()
    progress.say("loading the robot and the calibration model")
    robot = Robot(geometry_or_default(args.geometry))
    model = Model(robot.geometry, parameter_table())  # every leg angle has a tolerance
    tol, dist = read_tolerances(args.tolerances, model.parameters)
    progress.say(f"tolerance study: {args.poses} poses, {args.mc} Monte Carlo sets")
    res = study(
        robot, tol, dist, args.poses, args.samples, args.mc, args.seed, model, args.max_cond
    )
    progress.done()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary = {k: v for k, v in res.items() if k not in ("poses", "rms_pose", "p95_pose")}
    summary["geometry"] = robot.geometry.name
    summary["tolerances"] = str(args.tolerances)
    (out / "tolerance.json").write_text(json.dumps(summary, indent=2) + "\n")
    if not args.no_plots:
        plot_map(res, out / "tolerance_map.png")
    print(format_study(res))
    print(f"written to {out}/ in {time.time() - t0:.1f} s")
    return 0
