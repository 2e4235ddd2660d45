"""Replay a plan through the generated FK, as the controller would run it.

The actuators are interpolated with the planner's own polynomial (the cubic Hermite
of (q, q') at the knots, as a PVT servo drive does) at 1 kHz, and the NumPy FK (and
the C FK, when the C
backend's ``kinegen.cbuild`` is present) recovers the pose; the needle tip's distance
from the insertion line is reported at the knots and between them.
"""

import importlib
import tempfile
from pathlib import Path

import numpy as np

from ..status import describe_status

RATE_HZ = 1000.0


def interpolate(phase, rate_hz=RATE_HZ):
    """(t (m,), q (m, 6)) of a phase sampled at ``rate_hz``, its end knot included."""
    t0, t1 = phase.t[0], phase.t[-1]
    t = np.append(np.arange(t0, t1, 1.0 / rate_hz), t1)
    k = np.clip(np.searchsorted(phase.t, t, side="right") - 1, 0, len(phase.t) - 2)
    h = (phase.t[k + 1] - phase.t[k])[:, None]
    s = (t[:, None] - phase.t[k][:, None]) / h
    h00, h10, h01, h11 = (
        2 * s**3 - 3 * s**2 + 1,
        s**3 - 2 * s**2 + s,
        3 * s**2 - 2 * s**3,
        s**3 - s**2,
    )
    q0, q1, v0, v1 = phase.q[k], phase.q[k + 1], phase.qd[k], phase.qd[k + 1]
    return t, h00 * q0 + h10 * h * v0 + h01 * q1 + h11 * h * v1


def _numpy_fk(robot, q):
    r = robot.kin.fk(q)
    return r.value, r.status, r.leg, r.limit


def c_fk():
    """A (q (m, 6) -> poses (m, 6), status (m,)) callable from the generated C, or None
    with the reason (the C backend's ``kinegen.cbuild`` is written by another helper)."""
    try:
        cbuild = importlib.import_module("kinegen.cbuild")
    except ModuleNotFoundError:
        return None, "kinegen.cbuild is not available (the C backend is not built)"
    from .. import paths

    folder = paths.GENERATED / "paper_table1" / "c"
    if not folder.is_dir():
        return None, f"{folder} does not exist"
    try:
        lib = cbuild.load(cbuild.compile_shared(folder, Path(tempfile.mkdtemp())), "paper_table1")
    except Exception as err:  # a broken C build is reported, not fatal to the replay
        return None, f"the C backend did not build: {err}"

    def fk(q):
        b = lib.batch("fk", np.asarray(q, dtype=float))
        return b.values[0], b.status

    return fk, ""


def _deviation(robot, task, poses):
    tips = robot.needle_tip(poses)
    return task.line_deviation(tips), tips


def replay(plan, robot, rate_hz=RATE_HZ, use_c=True):
    """Deviations (mm) of the replayed needle tip; raises ValueError if a sample fails."""
    report = {}
    ins = plan.insertion
    samples = {"knots": ins.q, "1kHz": interpolate(ins, rate_hz)[1]}
    approach_q = interpolate(plan.approach, rate_hz)[1]
    for name, q in [("approach 1kHz", approach_q)] + list(samples.items()):
        _, status, leg, limit = _numpy_fk(robot, q)
        bad = np.flatnonzero(status != 0)
        if bad.size:
            i = bad[0]
            raise ValueError(
                f"replay ({name}, sample {i}): "
                f"{describe_status(int(status[i]), int(leg[i]), int(limit[i]))}"
            )
    for name, q in samples.items():
        poses = robot.kin.fk(q).value
        dev, tips = _deviation(robot, plan.task, poses)
        report[f"numpy_max_line_deviation_{name}_mm"] = float(dev.max())
        if name == "knots":
            report["numpy_entry_error_mm"] = float(np.linalg.norm(tips[0] - plan.task.entry))
            report["numpy_target_error_mm"] = float(np.linalg.norm(tips[-1] - plan.task.target))
    report["samples_1kHz"] = int(len(samples["1kHz"]) + len(approach_q))
    if use_c:
        fk, reason = c_fk()
        if fk is None:
            report["c"] = f"skipped: {reason}"
        else:
            for name, q in samples.items():
                poses, status = fk(q)
                if np.any(status != 0):
                    report[f"c_{name}"] = f"C FK failed at {int(np.sum(status != 0))} samples"
                    continue
                report[f"c_max_line_deviation_{name}_mm"] = float(
                    _deviation(robot, plan.task, poses)[0].max()
                )
    return report
