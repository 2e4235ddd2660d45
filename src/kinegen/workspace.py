"""The reachable workspace of each module, coloured by the conditioning of J_pose.

Reachable means: the whole robot's IK (``robot.ik(..., check=False)``) returns OK, so
every limit of the geometry holds (strokes, rail reach, active angles, tilt, S-joint
cones) and the pose is in the working mode of docs/conventions.md. Bottom poses whose rods
reach their rails but only in another assembly mode (IK status WRONG_MODE: past
det A = 0, or the common joint beyond rail 2) are drawn hatched and not counted.

Conditioning: the condition number of the module's 3x3 block of J_pose, with the
angle rows multiplied by the module's length (|b| for the bottom, r_c for the top,
docs/conventions.md's metrics) so that mm and rad mix in a dimensionally fair way. It is 1 for
an isotropic mechanism and infinite at a type-II singularity (det -> 0).

``kinegen workspace`` writes bottom_workspace.png, top_workspace.png and
workspace.json into ``--out`` and prints the edges and where conditioning blows up.
"""

import json
import math
import time
from pathlib import Path

import numpy as np

from .status import CODE

OK = CODE["OK"]
BOTTOM_PHI_DEG = (-30.0, 0.0, 30.0, 60.0)
TOP_QZ = (150.0, 200.0, 250.0, 300.0, 350.0)
ILL = 100.0  # a condition number above this is "ill-conditioned" in the report


def _cond(j, scale, where):
    """Condition numbers (...) of scale @ j where ``where``, NaN elsewhere (inf: singular)."""
    out = np.full(where.shape, np.nan)
    block = scale @ j[where]
    good = np.isfinite(block).all((-1, -2))
    s = np.linalg.svd(block[good], compute_uv=False)
    cond = np.full(len(block), np.inf)
    cond[good] = np.where(s[:, -1] > 0, s[:, 0] / np.maximum(s[:, -1], 1e-300), np.inf)
    out[where] = cond
    return out


def bottom_grid(robot, phi, x, y):
    """Reachability and conditioning of bottom poses (x, y, phi), top at home.

    Returns dict: reach (ny, nx) bool, other (IK OK but outside the working mode),
    cond (NaN where not reachable), det (bottom type-II det / its home value).
    """
    xx, yy = np.meshgrid(x, y)
    pose = np.broadcast_to(robot.home, xx.shape + (6,)).copy()
    pose[..., 0], pose[..., 1], pose[..., 2] = xx, yy, phi
    r = robot.ik(pose, check=False)
    reach = r.status == OK
    q = np.where(reach[..., None], r.value, robot.ik(robot.home))
    with np.errstate(all="ignore"):
        j, _, dets = robot.jacobian(q, pose)
    home_det = robot.jacobian(robot.ik(robot.home), robot.home)[2][0]
    cond = _cond(j[..., :3, :3], np.diag([1.0, 1.0, robot.kin.METRIC_B]), reach)
    return {
        "reach": reach,
        "other": r.status == CODE["WRONG_MODE"],
        "cond": cond,
        "det": np.where(reach, dets[..., 0] / home_det, np.nan),
        "status": r.status,
    }


def top_grid(robot, q_z, psi_x, psi_y):
    """Reachability and conditioning of top poses (q_z, psi_x, psi_y), bottom at home."""
    xx, yy = np.meshgrid(psi_x, psi_y)
    pose = np.broadcast_to(robot.home, xx.shape + (6,)).copy()
    pose[..., 3], pose[..., 4], pose[..., 5] = q_z, xx, yy
    r = robot.ik(pose, check=False)
    reach = r.status == OK
    q = np.where(reach[..., None], r.value, robot.ik(robot.home))
    with np.errstate(all="ignore"):
        j, _, dets = robot.jacobian(q, pose)
    home_det = robot.jacobian(robot.ik(robot.home), robot.home)[2][2]
    cond = _cond(j[..., 3:, 3:], np.diag([1.0, robot.kin.METRIC_R_C, robot.kin.METRIC_R_C]), reach)
    tilt = np.degrees(np.arccos(np.clip(np.cos(xx) * np.cos(yy), -1.0, 1.0)))
    return {
        "reach": reach,
        "cond": cond,
        "det": np.where(reach, dets[..., 2] / home_det, np.nan),
        "tilt": tilt,
        "status": r.status,
        "limit": r.limit,
    }


def _extent(values, mask):
    return [float(values[mask].min()), float(values[mask].max())] if mask.any() else None


def _worst(cond, xx, yy):
    if not np.isfinite(cond).any():
        return None
    k = int(np.nanargmax(np.where(np.isfinite(cond), cond, -1.0)))
    return {"cond": float(cond.flat[k]), "at": [float(xx.flat[k]), float(yy.flat[k])]}


def bottom_summary(robot, x, y, phi_deg):
    g = bottom_grid(robot, math.radians(phi_deg), x, y)
    xx, yy = np.meshgrid(x, y)
    reach, cond = g["reach"], g["cond"]
    row, col = int(np.argmin(np.abs(y))), int(np.argmin(np.abs(x)))
    cell = (x[1] - x[0]) * (y[1] - y[0])
    return g, {
        "phi_deg": phi_deg,
        "x_extent": _extent(xx, reach),
        "y_extent": _extent(yy, reach),
        "x_at_y0": _extent(x, reach[row]),
        "y_at_x0": _extent(y, reach[:, col]),
        "area_mm2": float(reach.sum() * cell),
        "ik_ok_outside_mode_mm2": float(g["other"].sum() * cell),
        "cond_median": float(np.nanmedian(cond)) if reach.any() else None,
        "worst": _worst(cond, xx, yy),
        "ill_fraction": float(np.mean(cond[reach] > ILL)) if reach.any() else None,
    }


def top_summary(robot, q_z, psi):
    g = top_grid(robot, q_z, psi, psi)
    xx, yy = np.degrees(np.meshgrid(psi, psi))
    reach, cond = g["reach"], g["cond"]
    binding = np.bincount(g["limit"][~reach].ravel(), minlength=7) if (~reach).any() else []
    names = ("none", "stroke", "active angle", "cone", "tilt", "rail reach", "leg reach")
    return g, {
        "q_z": q_z,
        "max_tilt_deg": float(g["tilt"][reach].max()) if reach.any() else None,
        # the largest tilt reachable in every direction (the inscribed circle)
        "tilt_all_directions_deg": float(g["tilt"][~reach].min()) if (~reach).any() else None,
        "psi_x_extent_deg": _extent(xx, reach),
        "cond_median": float(np.nanmedian(cond)) if reach.any() else None,
        "worst": _worst(cond, xx, yy),
        "min_det_ratio": float(np.nanmin(np.abs(g["det"]))) if reach.any() else None,
        "edge_limits": {
            n: int(c) for n, c in zip(names, binding, strict=False) if c and n != "none"
        },
    }


def qz_range(robot, n=4001):
    """q_z range at psi = 0 (bottom at home) and the limit that ends it on each side."""
    qz = np.linspace(0.0, 450.0, n)
    pose = np.broadcast_to(robot.home, (n, 6)).copy()
    pose[:, 3] = qz
    r = robot.ik(pose, check=False)
    ok = np.flatnonzero(r.status == OK)
    lo, hi = ok.min(), ok.max()
    from .status import describe_status

    def why(k):
        return (
            describe_status(int(r.status[k]), int(r.leg[k]), int(r.limit[k])) if 0 <= k < n else "-"
        )

    return {"min": float(qz[lo]), "max": float(qz[hi]), "below": why(lo - 1), "above": why(hi + 1)}


def bottom_singular_curve(robot, phis_deg=(-60.0, -50.0, -45.0, -40.0, -35.0, -30.0)):
    """x* on y = 0 where det A changes sign between x = 0 and the x edge, per phi."""
    from .simulate import _bottom_det, bottom_singular_x

    out = []
    for p in phis_deg:
        phi = math.radians(p)
        xs = np.linspace(0.0, -140.0, 281)
        d = np.array([_bottom_det(robot, x, 0.0, phi) for x in xs])
        s = np.sign(d)
        k = np.flatnonzero(s[1:] * s[:-1] < 0)
        if k.size:
            x_star = bottom_singular_x(robot, 0.0, phi, xs[k[0]], xs[k[0] + 1])
            out.append({"phi_deg": p, "x_star": float(x_star)})
    return out


def report(robot, out_dir, step_mm=2.0, step_deg=0.25, plots=True, **_):
    """Grids, pictures and the numbers: edges, tilt limits, where conditioning blows up."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # wide enough for the default rails (x = +-160) and strokes; far edges stay empty
    x = np.arange(-180.0, 180.0 + step_mm / 2, step_mm)
    y = np.arange(-300.0, 460.0 + step_mm / 2, step_mm)
    psi = np.radians(np.arange(-40.0, 40.0 + step_deg / 2, step_deg))
    bottom, top, b_panels, t_panels = [], [], [], []
    for p in BOTTOM_PHI_DEG:
        g, s = bottom_summary(robot, x, y, p)
        bottom.append(s)
        b_panels.append((f"phi = {p:g} deg", x, y, g["cond"], g["other"]))
    for z in TOP_QZ:
        g, s = top_summary(robot, z, psi)
        top.append(s)
        t_panels.append((f"q_z = {z:g} mm", np.degrees(psi), np.degrees(psi), g["cond"], None))
    summary = {
        "bottom": bottom,
        "top": top,
        "q_z_range_at_psi0": qz_range(robot),
        "bottom_singular_x_at_y0": bottom_singular_curve(robot),
    }
    if plots:
        from . import drawing

        summary["images"] = [
            drawing.workspace_panels(
                b_panels,
                out / "bottom_workspace.png",
                "Bottom module: reachable (p_x, p_y), top at home",
                "p_x [mm]",
                "p_y [mm]",
                "log10 cond(J_pose), phi row x |b|",
                cols=4,
                vlines=_rails(robot),
                panel=(3.0, 5.6),
            ),
            drawing.workspace_panels(
                t_panels,
                out / "top_workspace.png",
                "Top module: reachable (psi_x, psi_y), bottom at home",
                "psi_x [deg]",
                "psi_y [deg]",
                "log10 cond(J_pose), angle rows x r_c",
            ),
        ]
    summary["seconds"] = round(time.perf_counter() - t0, 2)
    g = robot.geometry
    summary["geometry"] = {"name": g.name, "source": g.source, "sha256": g.sha256}
    (out / "workspace.json").write_text(json.dumps(summary, indent=2))
    return summary


def _rails(robot):
    """x of the rail lines when the rails run along y_s (the default), else none."""
    b = robot.geometry.bottom
    if any(abs(u[0]) > 1e-12 for u in b.directions[:2]):
        return ()
    return (b.slider_reference[0][0], b.slider_reference[1][0])


def format_summary(s):
    lines = ["Bottom module (top at home), reachable within every limit and the working mode:"]
    for b in s["bottom"]:
        w = b["worst"]
        lines.append(
            f"  phi {b['phi_deg']:5.0f} deg: x at y=0 {_span(b['x_at_y0'])}, "
            f"y at x=0 {_span(b['y_at_x0'])}, "
            f"area {b['area_mm2'] / 1e3:.1f}e3 mm^2, cond median {b['cond_median']:.2f}, "
            f"max {w['cond']:.3g} at ({w['at'][0]:g}, {w['at'][1]:g}) mm, "
            f"{100 * b['ill_fraction']:.1f}% above {ILL:g}; "
            f"reached only in another assembly mode {b['ik_ok_outside_mode_mm2'] / 1e3:.1f}e3 mm^2"
        )
    for c in s["bottom_singular_x_at_y0"]:
        lines.append(
            f"  det A = 0 (type II) on y = 0 at x = {c['x_star']:.3f} mm "
            f"for phi = {c['phi_deg']:g} deg"
        )
    r = s["q_z_range_at_psi0"]
    lines.append(
        f"Top module (bottom at home): q_z at psi = 0 in [{r['min']:.2f}, {r['max']:.2f}] mm "
        f"(below: {r['below']}; above: {r['above']})"
    )
    for t in s["top"]:
        w = t["worst"]
        lines.append(
            f"  q_z {t['q_z']:5.0f} mm: max tilt {t['max_tilt_deg']:.2f} deg, in every direction "
            f"{t['tilt_all_directions_deg']:.2f} deg; cond median {t['cond_median']:.2f}, max "
            f"{w['cond']:.3g} at psi ({w['at'][0]:.2f}, {w['at'][1]:.2f}) deg, min |det_II|/home "
            f"{t['min_det_ratio']:.2e}; edge limits {t['edge_limits']}"
        )
    return "\n".join(lines)


def _span(e):
    return "-" if e is None else f"[{e[0]:g}, {e[1]:g}]"


def add_arguments(parser):
    parser.add_argument(
        "--out", default=None, help="output folder (default: out/workspace/<geometry name>)"
    )
    parser.add_argument("--step-mm", type=float, default=2.0, help="bottom grid step, mm")
    parser.add_argument("--step-deg", type=float, default=0.25, help="top grid step, deg")
    parser.add_argument("--no-plots", action="store_true", help="numbers only")


def run(args):
    from .geometry import geometry_or_default
    from .robot import Robot

    if not (args.step_mm > 0 and args.step_deg > 0):
        raise ValueError("--step-mm and --step-deg must be positive")
    s = report(
        Robot(geometry_or_default(args.geometry)),
        args.out,
        args.step_mm,
        args.step_deg,
        not args.no_plots,
    )
    print(format_summary(s))
    print(f"written to {args.out}/ in {s['seconds']} s")
    return 0
