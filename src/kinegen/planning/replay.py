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


def interpolate(phase, rate_hz=RATE_HZ, rates=False):
    """(t (m,), q (m, 6)) of a phase sampled at ``rate_hz``, its end knot included;
    with ``rates`` also the velocity q' (m, 6) of the same cubic."""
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
    q = h00 * q0 + h10 * h * v0 + h01 * q1 + h11 * h * v1
    if not rates:
        return t, q
    d00, d10, d01, d11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, 6 * s - 6 * s**2, 3 * s**2 - 2 * s
    return t, q, (d00 * q0 + d01 * q1) / h + d10 * v0 + d11 * v1


def between_knots(plan, robot, rate_hz=RATE_HZ, poses=None):
    """The limits on the 1 kHz replay (NumPy FK): the largest velocity over its limit
    per phase, and the samples whose FK status is not OK (a stroke, angle, S-joint cone
    or tilt limit crossed between knots, or a leg out of reach), with the first named.
    ``poses``: a dict that receives each phase's 1 kHz FK poses (the FK is the cost)."""
    vmax = plan.options.velocity_limits()
    report, bad_total, first = {}, 0, None
    for phase in plan.phases:
        t, q, qd = interpolate(phase, rate_hz, rates=True)
        report[f"{phase.name}_max_velocity_ratio_1kHz"] = float(np.max(np.abs(qd) / vmax))
        value, status, leg, limit = _numpy_fk(robot, q)
        if poses is not None:
            poses[phase.name] = value
        bad = np.flatnonzero(status != 0)
        bad_total += int(bad.size)
        if bad.size and first is None:
            i = bad[0]
            first = (
                f"{phase.name} at t = {t[i]:.4f} s: "
                f"{describe_status(int(status[i]), int(leg[i]), int(limit[i]))}"
            )
    report["limit_violations_1kHz"] = bad_total
    report["first_violation"] = first
    return report


def _numpy_fk(robot, q):
    r = robot.kin.fk(q)
    return r.value, r.status, r.leg, r.limit


_C_LIBS = {}  # inputs hash -> loaded library (one build per geometry and process)


def c_fk(geometry=None):
    """A (q (m, 6) -> poses (m, 6), status (m,)) callable from the generated C of
    ``geometry`` (default: the default robot's), or None with the reason. The committed
    generated/<name>/c is used when its inputs hash is current; any other geometry's C
    is rendered into the cache first, so the replay runs the plan's own robot."""
    try:
        cbuild = importlib.import_module("kinegen.cbuild")
    except ModuleNotFoundError:
        return None, "kinegen.cbuild is not available (the C backend is not built)"
    from .. import render
    from ..robot import default_geometry

    geometry = geometry if geometry is not None else default_geometry()
    digest = render.inputs_hash(geometry)
    if digest not in _C_LIBS:
        folder = _c_folder(geometry, digest)
        if isinstance(folder, str):
            return None, folder
        try:
            lib_path = cbuild.compile_shared(folder, Path(tempfile.mkdtemp()))
            _C_LIBS[digest] = cbuild.load(lib_path, geometry.name)
        except Exception as err:  # a broken C build is reported, not fatal to the replay
            return None, f"the C backend did not build: {err}"
    lib = _C_LIBS[digest]

    def fk(q):
        b = lib.batch("fk", np.asarray(q, dtype=float))
        return b.values[0], b.status

    return fk, ""


def _c_folder(geometry, digest):
    """The C folder of ``geometry``: the committed one when current (by the one
    staleness rule, ``kinegen.cache``), else rendered into the cache."""
    from .. import cache, paths, render

    committed = paths.GENERATED / geometry.name
    current = cache.manifest_digest(committed / render.MANIFEST) == digest
    if current and (committed / "c").is_dir():
        return committed / "c"
    out_root = cache.cache_root() / f"{digest[:16]}-c"
    try:
        render.generate(geometry, out_root, backends=["c"])
    except Exception as err:
        return f"the C backend of {geometry.name} did not render: {err}"
    return out_root / geometry.name / "c"


def _deviation(robot, task, poses):
    tips = robot.needle_tip(poses)
    return task.line_deviation(tips), tips


def replay(plan, robot, rate_hz=RATE_HZ, use_c=True):
    """Deviations (mm) of the replayed needle tip from the line, at the knots and at
    1 kHz between them, and the limits between knots (``between_knots``); raises
    ValueError if a sample leaves the workspace or crosses a limit."""
    fk_poses = {}
    report = between_knots(plan, robot, rate_hz, fk_poses)
    if report["limit_violations_1kHz"]:
        raise ValueError(f"replay: {report['first_violation']}")
    ins = plan.insertion
    samples = {"knots": ins.q, "1kHz": interpolate(ins, rate_hz)[1]}
    for name, q in samples.items():
        # the 1 kHz insertion poses are between_knots' own (same samples, same FK)
        poses = fk_poses[ins.name] if name == "1kHz" else robot.kin.fk(q).value
        dev, tips = _deviation(robot, plan.task, poses)
        report[f"numpy_max_line_deviation_{name}_mm"] = float(dev.max())
        if name == "knots":
            report["numpy_entry_error_mm"] = float(np.linalg.norm(tips[0] - plan.task.entry))
            report["numpy_target_error_mm"] = float(np.linalg.norm(tips[-1] - plan.task.target))
    report["samples_1kHz"] = int(sum(len(interpolate(p, rate_hz)[0]) for p in plan.phases))
    if use_c:
        fk, reason = c_fk(robot.geometry)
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
