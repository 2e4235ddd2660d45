"""Write a plan: actuator and pose trajectories (CSV and NPZ) and plots (PNG, Agg)."""

import csv
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .limits import ACTUATORS  # noqa: E402
from .replay import interpolate  # noqa: E402

POSE = ("p_x", "p_y", "phi", "q_z", "psi_x", "psi_y")


def _knots(plan, robot):
    rows = []
    for phase in plan.phases:
        tips = robot.needle_tip(phase.pose)
        for i, t in enumerate(phase.t):
            rows.append([phase.name, t, *phase.q[i], *phase.qd[i], *phase.pose[i], *tips[i]])
    return rows


def _units(names, unit):
    return [f"{n} [{unit}]" for n in names]


ACTUATOR_UNITS = ("mm", "mm", "mm", "rad", "rad", "rad")
POSE_UNITS = ("mm", "mm", "rad", "mm", "rad", "rad")


def write_csv(plan, robot, path):
    """The knots: phase, time, actuators and their rates, pose, needle tip (units in
    the header)."""
    header = [
        "phase",
        "t [s]",
        *(f"{a} [{u}]" for a, u in zip(ACTUATORS, ACTUATOR_UNITS, strict=True)),
        *(f"{a}_dot [{u}/s]" for a, u in zip(ACTUATORS, ACTUATOR_UNITS, strict=True)),
        *(f"{p} [{u}]" for p, u in zip(POSE, POSE_UNITS, strict=True)),
        *_units(("tip_x", "tip_y", "tip_z"), "mm"),
    ]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for row in _knots(plan, robot):
            w.writerow([row[0]] + [f"{x:.17g}" for x in row[1:]])


def write_samples_csv(plan, path, rate_hz=1000.0):
    """The actuator set-points at ``rate_hz`` (what a controller streams)."""
    header = [
        "phase",
        "t [s]",
        *(f"{a} [{u}]" for a, u in zip(ACTUATORS, ACTUATOR_UNITS, strict=True)),
        *(f"{a}_dot [{u}/s]" for a, u in zip(ACTUATORS, ACTUATOR_UNITS, strict=True)),
    ]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for phase in plan.phases:
            t, q, qd = interpolate(phase, rate_hz, rates=True)
            for i in range(len(t)):
                w.writerow([phase.name] + [f"{x:.17g}" for x in (t[i], *q[i], *qd[i])])


def write_npz(plan, robot, path, rate_hz=1000.0):
    arrays = {}
    for p in plan.phases:
        t, q = interpolate(p, rate_hz)
        arrays.update(
            {
                f"{p.name}_t": p.t,
                f"{p.name}_q": p.q,
                f"{p.name}_qd": p.qd,
                f"{p.name}_qdd": p.qdd,
                f"{p.name}_jerk": p.jerk,
                f"{p.name}_pose": p.pose,
                f"{p.name}_tip": robot.needle_tip(p.pose),
                f"{p.name}_t_1kHz": t,
                f"{p.name}_q_1kHz": q,
            }
        )
    np.savez(path, entry=plan.task.entry, target=plan.task.target, start_q=plan.start_q, **arrays)


def plot_actuators(plan, path, rate_hz=1000.0):
    fig, axes = plt.subplots(2, 3, figsize=(12, 6), sharex=True)
    for phase in plan.phases:
        t, q = interpolate(phase, rate_hz)
        for j, ax in enumerate(axes.ravel()):
            scale = 1.0 if j < 3 else 180 / np.pi
            ax.plot(t, q[:, j] * scale, label=phase.name)
            ax.plot(phase.t, phase.q[:, j] * scale, ".", ms=3, color="k")
    for j, ax in enumerate(axes.ravel()):
        ax.set_title(ACTUATORS[j] + (" [mm]" if j < 3 else " [deg]"))
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend()
    fig.suptitle(f"actuators ({plan.options.objective}-optimal, {plan.options.knots} knots/phase)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_tip(plan, robot, path, rate_hz=1000.0):
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    for phase in plan.phases:
        _, q = interpolate(phase, rate_hz)
        tips = robot.needle_tip(robot.kin.fk(q).value)
        ax.plot(*tips.T, label=f"{phase.name} (FK of 1 kHz actuators)")
    e, t = plan.task.entry, plan.task.target
    ax.plot(*np.column_stack([e, t]), "k--", lw=1, label="insertion line")
    ax.scatter(*e, color="g", label="entry")
    ax.scatter(*t, color="r", label="target")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_all(plan, robot, folder, report):
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    write_csv(plan, robot, folder / "plan.csv")
    write_samples_csv(plan, folder / "plan_1kHz.csv")
    write_npz(plan, robot, folder / "plan.npz")
    plot_actuators(plan, folder / "actuators.png")
    plot_tip(plan, robot, folder / "needle_tip.png")
    (folder / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    return sorted(p.name for p in folder.iterdir())
