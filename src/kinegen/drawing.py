"""Pictures: the robot as a stick figure, tracking curves, errors, workspace maps.

matplotlib with the Agg backend (files only, no display). Every function writes one
PNG and returns its path. Lengths in mm, angles in degrees on the axes.
"""

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the backend)
import numpy as np  # noqa: E402

# The top module's legs sit at these angles about z_b (ROBOT.md).
LEG_ANGLES = np.array([0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0])
FLOOR = 1e-16  # errors below this are drawn on it (log axes cannot show 0)
DPI = 110


# ---------------------------------------------------------------- stick figure
def _rot_z(phi):
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def robot_points(robot, pose):
    """Joint positions in {s} (mm) of one pose (6,): a dict of (k, 3) arrays.

    rails (2 rails x 2 ends), sliders s_i, platform joints B_i, top base joints O_i1,
    knees O_i2, spherical joints O_i3, platform origin O_c, needle tip.
    The legs are built from the joint angles (IK), the platform from T_sc, so a
    drawing where the legs do not meet the platform shows a kinematics error.
    """
    g = robot.geometry.numeric_values()
    pose = np.asarray(pose, dtype=float)
    q = robot.ik(pose)
    theta = robot.kin.top_ik_full(pose[3:]).value
    u = np.array([g["u_x"], g["u_y"], 0.0])
    a = np.array([[g[f"a{i}_x"], g[f"a{i}_y"], 0.0] for i in (1, 2, 3)])
    b = np.array([[g[f"b{i}_x"], g[f"b{i}_y"], 0.0] for i in (1, 2, 3)])
    stroke = np.array([robot.kin.STROKE_MIN, robot.kin.STROKE_MAX])  # (2, 3)
    rails = np.concatenate([a[i] + stroke[:, i, None] * u for i in (0, 1)])  # rail 1, rail 2
    p, rot = np.array([pose[0], pose[1], 0.0]), _rot_z(pose[2])
    e = np.stack([np.cos(LEG_ANGLES), np.sin(LEG_ANGLES), np.zeros(3)], -1)
    z = np.array([0.0, 0.0, 1.0])
    o1 = g["r_b"] * e
    link1 = g["l_1"] * (np.cos(theta[:3, None]) * e - np.sin(theta[:3, None]) * z)
    link2 = g["l_2"] * (np.cos(theta[3:, None]) * e - np.sin(theta[3:, None]) * z)
    to_s = lambda x: p + x @ rot.T  # noqa: E731  {b} -> {s}
    t_sc = robot.transform(pose)
    return {
        "rails": rails,
        "sliders": a + q[:3, None] * u,
        "joints": p + b @ rot.T,
        "centre_b": p,
        "base": to_s(o1),
        "knees": to_s(o1 + link1),
        "spheres": to_s(o1 + link1 + link2),
        "centre_c": t_sc[:3, 3],
        "tip": robot.needle_tip(pose),
    }


def _closed(points):
    return np.vstack([points, points[:1]])


def draw_robot(ax, pts, view, color, alpha=1.0, label=None):
    """Draw one pose's stick figure on 2D axes; view 'xy' (top) or 'xz'/'yz' (side)."""
    i, j = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}[view]

    def line(a, b, **kw):
        ax.plot([a[i], b[i]], [a[j], b[j]], color=color, alpha=alpha, **kw)

    for k in range(3):
        line(pts["sliders"][k], pts["joints"][k], lw=1.6)  # rods
        line(pts["centre_b"], pts["joints"][k], lw=2.4)  # platform arms
        line(pts["base"][k], pts["knees"][k], lw=1.6)  # lower links
        line(pts["knees"][k], pts["spheres"][k], lw=1.2, ls="--")  # upper links
    base, top = _closed(pts["base"]), _closed(pts["spheres"])
    ax.plot(base[:, i], base[:, j], color=color, alpha=alpha, lw=2.4)
    ax.fill(top[:, i], top[:, j], color=color, alpha=0.25 * alpha, lw=0)
    ax.plot(top[:, i], top[:, j], color=color, alpha=alpha, lw=1.8, label=label)
    ax.plot(pts["sliders"][:, i], pts["sliders"][:, j], "s", color=color, alpha=alpha, ms=6)
    ax.plot(
        [pts["centre_c"][i], pts["tip"][i]],
        [pts["centre_c"][j], pts["tip"][j]],
        color="crimson",
        alpha=alpha,
        lw=2.2,
    )
    ax.plot(pts["tip"][i], pts["tip"][j], "v" if view != "xy" else "o", color="crimson", ms=4)


def _draw_rails(ax, pts, view):
    i, j = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}[view]
    r = pts["rails"]
    for k in (0, 2):
        ax.plot(
            r[k : k + 2, i], r[k : k + 2, j], color="0.35", lw=5, alpha=0.5, solid_capstyle="butt"
        )


def snapshot_figure(robot, traj, path, instants=5, title=""):
    """Top view and side view of the robot at ``instants`` times along ``traj``."""
    idx = np.linspace(0, len(traj) - 1, instants).round().astype(int)
    cmap = plt.get_cmap("viridis")
    fig, (top, side) = plt.subplots(
        1, 2, figsize=(12, 6.2), gridspec_kw={"width_ratios": [1, 1.25]}
    )
    for n, k in enumerate(idx):
        pts = robot_points(robot, traj.pose[k])
        if n == 0:
            _draw_rails(top, pts, "xy")
            _draw_rails(side, pts, "xz")
        color = cmap(n / max(instants - 1, 1) * 0.9)
        label = f"t = {traj.t[k]:.2f} s"
        draw_robot(top, pts, "xy", color, label=label)
        draw_robot(side, pts, "xz", color, label=label)
    tips = robot.needle_tip(traj.pose)
    centres = traj.pose[:, :2]
    top.plot(centres[:, 0], centres[:, 1], "k:", lw=1, label="O_b path")
    top.plot(tips[:, 0], tips[:, 1], color="crimson", lw=0.8, ls=":", label="tip path")
    side.plot(tips[:, 0], tips[:, 2], color="crimson", lw=0.8, ls=":")
    _frame(top, "top view (x_s, y_s)", "x [mm]", "y [mm]")
    _frame(side, "side view (x_s, z_s)", "x [mm]", "z [mm]")
    top.legend(fontsize=8, loc="upper left")
    fig.suptitle(title)
    return _save(fig, path)


def _frame(ax, title, xlabel, ylabel):
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)


def _save(fig, path):
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return str(path)


# ---------------------------------------------------------------- curves
def _units(name):
    return "deg" if name in ("phi", "psi_x", "psi_y") else "mm"


def tracking_figure(traj, exact, encoder, names, path, title="", tip=None):
    """Commanded vs recovered per coordinate, and the errors over time (log scale).

    exact, encoder: run_trajectory results (noise-free actuators, encoder readings).
    """
    from .simulate import POSE_NAMES

    n = len(names)
    fig, axes = plt.subplots(n + 1, 1, figsize=(9, 2.0 * n + 3.2), sharex=True)
    t = traj.t
    step = max(len(t) // 25, 1)
    for ax, name in zip(axes[:-1], names, strict=False):
        c = POSE_NAMES.index(name)
        scale = 180.0 / math.pi if _units(name) == "deg" else 1.0
        ax.plot(t, traj.pose[:, c] * scale, "k-", lw=2.0, label="commanded")
        ax.plot(
            t[::step],
            exact["recovered"][::step, c] * scale,
            "o",
            ms=4,
            mfc="none",
            label="IK -> FK",
        )
        ax.plot(
            t[::step],
            encoder["recovered"][::step, c] * scale,
            "x",
            ms=4,
            label="IK -> encoders -> FK",
        )
        ax.set_ylabel(f"{name} [{_units(name)}]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    ax = axes[-1]
    colors = plt.get_cmap("tab10")
    for k, name in enumerate(names):
        c = POSE_NAMES.index(name)
        ax.semilogy(
            t, np.maximum(exact["err"][:, c], FLOOR), color=colors(k), lw=0.8, label=f"{name}"
        )
        ax.semilogy(t, np.maximum(encoder["err"][:, c], FLOOR), color=colors(k), lw=0.6, alpha=0.6)
    ax.semilogy(t, np.maximum(exact["tip"], FLOOR), color="crimson", lw=0.8, label="tip [mm]")
    ax.semilogy(t, np.maximum(encoder["tip"], FLOOR), color="crimson", lw=0.6, alpha=0.6)
    ax.set_ylim(FLOOR / 2, 1.0)
    ax.set_ylabel("|error| [mm, deg]")
    ax.set_xlabel("t [s]")
    ax.text(0.01, 0.05, "exact IK/FK (bottom band)", transform=ax.transAxes, fontsize=8)
    ax.text(0.01, 0.80, "with encoders (top band)", transform=ax.transAxes, fontsize=8)
    ax.legend(fontsize=8, ncol=n + 1, loc="center right")
    ax.grid(alpha=0.3, which="both")
    fig.suptitle(title)
    return _save(fig, path)


def singularity_figure(sing, path):
    """det A, conditioning and errors against the distance to the singular x*."""
    d = sing["distance"]
    keep = d > 0
    fig, ax = plt.subplots(figsize=(8.5, 5.2))
    ax.loglog(d[keep], np.abs(sing["det_ratio"][keep]), "k-", label="|det A| / det A(home)")
    ax.loglog(d[keep], 1.0 / sing["cond"][keep], "k--", label="1 / cond(J_pose)")
    enc = sing["noisy"]["err"][keep, :2].max(-1)
    ex = sing["exact"]["err"][keep, :2].max(-1)
    ax.loglog(
        d[keep],
        np.maximum(enc, FLOOR),
        color="tab:orange",
        lw=0.8,
        label="error with encoders [mm]",
    )
    ax.loglog(
        d[keep], np.maximum(ex, FLOOR), color="tab:blue", lw=0.8, label="exact IK/FK error [mm]"
    )
    ax.invert_xaxis()
    ax.set_xlabel(
        f"distance to the singular x* = {sing['x_star']:.3f} mm [mm]"
        f"  (y = 0, phi = {math.degrees(sing['phi']):.0f} deg)"
    )
    ax.set_ylabel("ratio / mm")
    ax.set_title("Bottom module approaching a type-II singularity (det A -> 0)", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return _save(fig, path)


def simulation_figures(robot, runs, sing, out):
    """All of ``kinegen simulate``'s pictures; returns their paths."""
    out = Path(out)
    paths = []
    for name, (exact, enc) in runs.items():
        traj = exact["traj"]
        if name == "bottom":
            names, title = ("p_x", "p_y", "phi"), "Fig. 6: bottom module"
        else:
            names, title = ("q_z", "psi_x", "psi_y"), "Fig. 7: top module and needle insertion"
        paths.append(snapshot_figure(robot, traj, out / f"{name}_robot.png", title=title))
        paths.append(tracking_figure(traj, exact, enc, names, out / f"{name}_tracking.png", title))
    if sing is not None:
        paths.append(singularity_figure(sing, out / "singularity.png"))
    return paths


# ---------------------------------------------------------------- workspace maps
def workspace_panels(panels, path, title, xlabel, ylabel, cbar_label):
    """Maps of log10(condition number) over a grid, NaN where unreachable.

    panels: list of (subtitle, x (nx,), y (ny,), cond (ny, nx), other (ny, nx) bool or None);
    ``other`` marks points that pass IK but leave the working mode (hatched grey).
    """
    n = len(panels)
    cols = min(n, 3)
    rows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 4.4 * rows), squeeze=False)
    vmax = max(np.nanmax(np.log10(p[3])) for p in panels if np.isfinite(p[3]).any())
    vmax = min(vmax, 4.0)
    image = None
    for ax, (sub, x, y, cond, other) in zip(axes.flat, panels, strict=False):
        if other is not None and other.any():
            ax.contourf(
                x, y, other.astype(float), levels=[0.5, 1.5], colors=["0.8"], hatches=["//"]
            )
        image = ax.pcolormesh(
            x, y, np.log10(cond), vmin=0.0, vmax=vmax, cmap="viridis_r", shading="auto"
        )
        ax.set_title(sub, fontsize=10)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_aspect("equal", adjustable="box")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle(title)
    fig.tight_layout()
    fig.colorbar(image, ax=axes, shrink=0.8, label=cbar_label)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return str(path)
