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
    bg, tg = robot.geometry.bottom, robot.geometry.top
    pose = np.asarray(pose, dtype=float)
    q = robot.ik(pose)
    theta = robot.kin.top_ik_full(pose[3:]).value
    u = np.array([[*d, 0.0] for d in bg.directions])  # per slider
    a = np.array([[*x, 0.0] for x in bg.slider_reference])
    b = np.array([[*x, 0.0] for x in bg.platform_joints])
    stroke = np.array([robot.kin.STROKE_MIN, robot.kin.STROKE_MAX])  # (2, 3)
    rails = np.concatenate([a[i] + stroke[:, i, None] * u[i] for i in (0, 1)])  # rail 1, 2
    p, rot = np.array([pose[0], pose[1], 0.0]), _rot_z(pose[2])
    alpha = np.asarray(tg.base_angle)  # each leg's plane about z_b (docs/conventions.md)
    e = np.stack([np.cos(alpha), np.sin(alpha), np.zeros(3)], -1)
    z = np.array([0.0, 0.0, 1.0])
    th1 = theta[:3] + np.asarray(tg.active_angle_zero)  # the physical angle: reading + o_i
    o1 = np.asarray(tg.base_radius)[:, None] * e
    link1 = np.asarray(tg.lower_link)[:, None] * (
        np.cos(th1[:, None]) * e - np.sin(th1[:, None]) * z
    )
    link2 = np.asarray(tg.upper_link)[:, None] * (
        np.cos(theta[3:, None]) * e - np.sin(theta[3:, None]) * z
    )
    to_s = lambda x: p + x @ rot.T  # noqa: E731  {b} -> {s}
    t_sc = robot.transform(pose)
    return {
        "rails": rails,
        "sliders": a + q[:3, None] * u,  # s_i = a_i + d_i u_i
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


def draw_robot(ax, pts, view, color, alpha=1.0, label=None, legs_alpha=None):
    """Draw one pose's stick figure on 2D axes; view 'xy' (top) or 'xz'/'yz' (side).

    Rods solid, top lower links solid, upper links dashed, moving platform filled,
    sliders as squares, needle in red. ``legs_alpha`` fades the top module's legs
    (in a top view they hide the bottom module).
    """
    i, j = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}[view]
    legs_alpha = alpha if legs_alpha is None else legs_alpha

    def line(a, b, a_=alpha, **kw):
        ax.plot([a[i], b[i]], [a[j], b[j]], color=color, alpha=a_, **kw)

    for k in range(3):
        line(pts["sliders"][k], pts["joints"][k], lw=1.8)  # rods
        line(pts["centre_b"], pts["joints"][k], lw=2.6)  # platform arms
        line(pts["base"][k], pts["knees"][k], a_=legs_alpha, lw=1.4)  # lower links
        line(pts["knees"][k], pts["spheres"][k], a_=legs_alpha, lw=1.1, ls="--")  # upper
    base, top = _closed(pts["base"]), _closed(pts["spheres"])
    ax.plot(base[:, i], base[:, j], color=color, alpha=alpha, lw=2.6)
    ax.fill(top[:, i], top[:, j], color=color, alpha=0.2 * alpha, lw=0)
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


VIEW_LABELS = {
    "xy": ("top view (x_s, y_s)", "x [mm]", "y [mm]"),
    "xz": ("side view (x_s, z_s)", "x [mm]", "z [mm]"),
    "yz": ("side view (y_s, z_s)", "y [mm]", "z [mm]"),
}


def snapshot_figure(robot, traj, path, instants=5, title="", views=("xy", "xz"), zoom=None):
    """The robot at ``instants`` times along ``traj``, in each of ``views``.

    zoom: half-width in mm of a top view centred on the platform's path (None: all).
    """
    idx = np.linspace(0, len(traj) - 1, instants).round().astype(int)
    cmap = plt.get_cmap("viridis")
    fig, axes = plt.subplots(1, len(views), figsize=(5.6 * len(views), 6.2))
    tips = robot.needle_tip(traj.pose)
    centres = np.column_stack([traj.pose[:, :2], np.zeros(len(traj))])
    for n, k in enumerate(idx):
        pts = robot_points(robot, traj.pose[k])
        color = cmap(n / max(instants - 1, 1) * 0.9)
        for ax, view in zip(axes, views, strict=True):
            if n == 0:
                _draw_rails(ax, pts, view)
            fade = 0.3 if view == "xy" and zoom is None else None
            draw_robot(ax, pts, view, color, label=f"t = {traj.t[k]:.2f} s", legs_alpha=fade)
    for ax, view in zip(axes, views, strict=True):
        i, j = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}[view]
        if view == "xy":
            ax.plot(centres[:, 0], centres[:, 1], "k:", lw=1.2, label="O_b path")
        ax.plot(tips[:, i], tips[:, j], color="crimson", lw=1.0, ls=":", label="needle tip path")
        _frame(ax, *VIEW_LABELS[view])
        if view == "xy" and zoom is not None:
            c = tips[:, :2].mean(0)
            ax.set_xlim(c[0] - zoom, c[0] + zoom)
            ax.set_ylim(c[1] - zoom, c[1] + zoom)
            ax.set_aspect("equal", adjustable="box")
    axes[0].legend(fontsize=8, loc="upper left")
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


def _envelope(err, t, window_s=0.02):
    """Running max over windows of ``window_s`` seconds (one value per window)."""
    n = max(int(round(window_s / max(t[1] - t[0], 1e-12))), 1)
    m = len(err) // n * n
    if m == 0:
        return t, err
    env = np.nanmax(err[:m].reshape(-1, n), axis=1)
    return t[:m].reshape(-1, n)[:, n // 2], env


def tracking_figure(traj, exact, encoder, names, path, title="", tip=False):
    """Commanded vs recovered per coordinate (and the needle tip), then errors (log).

    exact, encoder: run_trajectory results (noise-free actuators, encoder readings).
    The error panel shows the running max over 20 ms windows.
    """
    from .names import POSE_NAMES

    rows = len(names) + (1 if tip else 0) + 1
    fig, axes = plt.subplots(rows, 1, figsize=(9, 1.9 * rows + 1.6), sharex=True)
    t = traj.t
    step = max(len(t) // 25, 1)
    for ax, name in zip(axes, names, strict=False):
        c = POSE_NAMES.index(name)
        scale = 180.0 / math.pi if _units(name) == "deg" else 1.0
        ax.plot(t, traj.pose[:, c] * scale, "k-", lw=2.0, label="commanded")
        rec, enc = exact["recovered"][:, c] * scale, encoder["recovered"][:, c] * scale
        ax.plot(t[::step], rec[::step], "o", ms=5, mfc="none", label="IK -> FK")
        ax.plot(t[::step], enc[::step], "x", ms=4, label="IK -> encoders -> FK")
        ax.set_ylabel(f"{name} [{_units(name)}]")
        ax.grid(alpha=0.3)
    if tip:
        ax = axes[len(names)]
        cmd, rec = exact["tip_cmd"], exact["tip_rec"]
        colors3 = ("tab:blue", "tab:green", "tab:purple")
        for k, (axis, col) in enumerate(zip("xyz", colors3, strict=True)):
            ax.plot(t, cmd[:, k] - cmd[0, k], color=col, lw=2.0, label=f"{axis} commanded")
            ax.plot(t[::step], rec[::step, k] - cmd[0, k], "o", ms=4, mfc="none", color=col)
        ax.set_ylabel("tip - tip(0) [mm]")
        ax.legend(fontsize=7, loc="center left", ncol=3)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    ax = axes[-1]
    colors = plt.get_cmap("tab10")
    series = [(name, POSE_NAMES.index(name), colors(k)) for k, name in enumerate(names)]
    for run, ls, alpha in ((exact, "-", 1.0), (encoder, "-", 0.75)):
        for name, c, color in series:
            tt, env = _envelope(run["err"][:, c], t)
            ax.semilogy(
                tt,
                np.maximum(env, FLOOR),
                ls,
                color=color,
                lw=1.0,
                alpha=alpha,
                label=f"{name} [{_units(name)}]" if run is exact else None,
            )
        tt, env = _envelope(run["tip"], t)
        ax.semilogy(
            tt,
            np.maximum(env, FLOOR),
            ls,
            color="crimson",
            lw=1.0,
            alpha=alpha,
            label="tip [mm]" if run is exact else None,
        )
    _phase_lines(axes, traj)
    ax.set_ylim(FLOOR / 2, 1.0)
    ax.set_ylabel("|error|, 20 ms max")
    ax.set_xlabel("t [s]")
    ax.text(0.01, 0.06, "exact IK -> FK: rounding only", transform=ax.transAxes, fontsize=8)
    ax.text(0.01, 0.86, "with encoders: quantization", transform=ax.transAxes, fontsize=8)
    ax.legend(fontsize=8, ncol=len(names) + 1, loc="center right")
    ax.grid(alpha=0.3, which="both")
    fig.suptitle(title)
    return _save(fig, path)


def _phase_lines(axes, traj):
    """Vertical lines where the trajectory's phase changes, labelled on the first axes."""
    if traj.phase is None:
        return
    change = np.flatnonzero(traj.phase[1:] != traj.phase[:-1]) + 1
    for k in change:
        for ax in axes:
            ax.axvline(traj.t[k], color="0.5", lw=0.8, ls="--")
        axes[0].text(
            traj.t[k], axes[0].get_ylim()[1], f" {traj.phase[k]}", fontsize=8, va="top", color="0.3"
        )


def singularity_figure(sing, path):
    """det A and conditioning, then the errors, against the distance to the singular x*."""
    d = sing["distance"]
    keep = d > 0
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8.5, 7.0), sharex=True)
    top.loglog(d[keep], np.abs(sing["det_ratio"][keep]), "k-", label="|det A| / det A(home)")
    top.loglog(d[keep], sing["cond"][keep], "k--", label="cond(J_pose), phi row x |b|")
    top.set_ylabel("ratio")
    top.legend(fontsize=8)
    top.grid(alpha=0.3, which="both")
    top.set_title("Bottom module approaching a type-II singularity (det A -> 0)", fontsize=10)
    enc = sing["noisy"]["err"][keep, :2].max(-1)
    ex = sing["exact"]["err"][keep, :2].max(-1)
    failed = sing["noisy"]["status"][keep] != 0
    bottom.loglog(
        d[keep],
        np.maximum(enc, FLOOR),
        ".",
        ms=2,
        color="tab:orange",
        label="with encoders: max(|dp_x|, |dp_y|) [mm]",
    )
    bottom.loglog(
        d[keep], np.maximum(ex, FLOOR), ".", ms=2, color="tab:blue", label="exact IK -> FK [mm]"
    )
    if failed.any():
        y = np.full(failed.sum(), 1.0)
        bottom.loglog(
            d[keep][failed],
            y,
            "|",
            color="crimson",
            ms=8,
            label=f"reading with no real assembly ({failed.sum()} samples)",
        )
    bottom.invert_xaxis()
    bottom.set_ylim(FLOOR / 2, 10.0)
    bottom.set_xlabel(
        f"distance to x* = {sing['x_star']:.3f} mm [mm]"
        f"  (y = {sing['y']:g} mm, phi = {math.degrees(sing['phi']):.0f} deg)"
    )
    bottom.set_ylabel("|error| [mm]")
    bottom.legend(fontsize=8, loc="center left")
    bottom.grid(alpha=0.3, which="both")
    return _save(fig, path)


def simulation_figures(robot, runs, sing, out):
    """All of ``kinegen simulate``'s pictures; returns their paths."""
    out = Path(out)
    paths = []
    for name, (exact, enc) in runs.items():
        traj = exact["traj"]
        if name == "bottom":
            names, title = ("p_x", "p_y", "phi"), "Fig. 6: bottom module"
            views, zoom = ("xy", "xz"), None
        else:
            names, title = ("q_z", "psi_x", "psi_y"), "Fig. 7: top module and needle insertion"
            views, zoom = ("xy", "xz", "yz"), 110.0
        exact = dict(exact, tip_cmd=robot.needle_tip(traj.pose))
        exact["tip_rec"] = robot.needle_tip(exact["recovered"], nan_rows=True)  # failed: NaN
        shot = snapshot_figure(robot, traj, out / f"{name}_robot.png", 5, title, views, zoom)
        paths.append(shot)
        paths.append(
            tracking_figure(
                traj, exact, enc, names, out / f"{name}_tracking.png", title, tip=name == "top"
            )
        )
    if sing is not None:
        paths.append(singularity_figure(sing, out / "singularity.png"))
    return paths


# ---------------------------------------------------------------- workspace maps
def workspace_panels(
    panels, path, title, xlabel, ylabel, cbar_label, cols=3, vlines=(), panel=(4.3, 4.6)
):
    """Maps of log10(condition number) over a grid, blank where unreachable.

    panels: list of (subtitle, x (nx,), y (ny,), cond (ny, nx), other (ny, nx) bool or None);
    ``other`` marks points the rods reach only in another assembly mode (hatched grey).
    Contours at cond = 10 and 100 show where the conditioning degrades; ``vlines``
    draws vertical reference lines (the rails).
    """
    n = len(panels)
    cols = min(n, cols)
    rows = int(math.ceil(n / cols))
    size = (panel[0] * cols + 1.0, panel[1] * rows + 0.4)
    fig, axes = plt.subplots(rows, cols, figsize=size, squeeze=False)
    vmax = 3.0  # cond 1000 and above share the darkest colour
    image = None
    for ax, (sub, x, y, cond, other) in zip(axes.flat, panels, strict=False):
        if other is not None and other.any():
            ax.contourf(
                x, y, other.astype(float), levels=[0.5, 1.5], colors=["0.85"], hatches=["//"]
            )
        log = np.log10(cond)
        image = ax.pcolormesh(x, y, log, vmin=0.0, vmax=vmax, cmap="viridis_r", shading="auto")
        if np.isfinite(log).any():
            cs = ax.contour(
                x,
                y,
                np.where(np.isfinite(log), log, np.nan),
                levels=[1.0, 2.0],
                colors=["white", "crimson"],
                linewidths=0.9,
            )
            ax.clabel(cs, fmt={1.0: "10", 2.0: "100"}, fontsize=7)
        for v in vlines:
            ax.axvline(v, color="0.4", lw=3, alpha=0.4)
        ax.set_title(sub, fontsize=10)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_aspect("equal", adjustable="box")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 0.92, 1))
    cax = fig.add_axes((0.93, 0.15, 0.015, 0.7))
    fig.colorbar(image, cax=cax, label=cbar_label)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return str(path)
