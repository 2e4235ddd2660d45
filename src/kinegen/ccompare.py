"""The generated C against the NumPy module on random rows (tests, ``kinegen build``).

Measured (default geometry, gcc 12 -O2, x86-64, 10,000 random rows; tests/test_c_backend.py,
docs/c_backend.md): the double build agrees with the NumPy backend to <= 1e-11 (normwise
per row) for every function, with identical status/leg/limit except on ill-posed rows and
on top-FK searches from arbitrary actuators; the float build to 2e-6 (IK), 1.1e-5 (top
FK), 2.2e-4 (bottom FK, near-singular rows), 1.2e-4 (Jacobian).
"""

from pathlib import Path

import numpy as np

from .ccompile import compile_shared, find_compiler, geometry_name
from .cwrap import load

POSE_LOW = np.array([-120.0, -120.0, -0.5, -70.0, -0.45, -0.45])  # around home
POSE_HIGH = np.array([120.0, 120.0, 0.5, 70.0, 0.45, 0.45])


def random_inputs(kin, rng, n):
    """Rows to compare on: poses in a box around home (some out of reach), actuators
    (half the IK of those poses, half uniform over and beyond the limits) and
    previous poses (the true pose nudged, or random where there is none)."""
    home = np.asarray(kin.HOME_POSE, dtype=float)
    pose = home + rng.uniform(POSE_LOW, POSE_HIGH, (n, 6))
    r = kin.ik(pose)
    q = np.empty((n, 6))
    lo = np.r_[kin.STROKE_MIN * 1.05, [kin.THETA_MIN - 0.05] * 3]
    hi = np.r_[kin.STROKE_MAX * 1.05, [kin.THETA_MAX + 0.05] * 3]
    q[:] = rng.uniform(lo, hi, (n, 6))
    use = (r.status == 0) & (np.arange(n) % 2 == 0)
    q[use] = r.value[use]
    prev = home + rng.uniform(POSE_LOW, POSE_HIGH, (n, 6))
    prev[use] = pose[use] + rng.normal(0.0, [2.0, 2.0, 0.02, 2.0, 0.02, 0.02], (use.sum(), 6))
    return {"pose": pose, "q": q, "previous": prev, "q_of_pose": np.where(use[:, None], q, np.nan)}


def rel_error(a, b):
    """Componentwise: max |a - b| / max(1, |b|) over the entries (0 for no entries)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


def normwise_error(a, b):
    """Normwise per row: max over rows of |a - b|_inf / max(1, |b|_inf) (Higham's
    normwise relative error; a small entry computed from large ones, such as q_y of
    0.5 mm from 200 mm links, is judged at the scale of the row)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.size == 0:
        return 0.0
    a, b = a.reshape(a.shape[0], -1), b.reshape(b.shape[0], -1)
    num = np.abs(a - b).max(-1)
    return float(np.max(num / np.maximum(1.0, np.abs(b).max(-1))))


def _numpy_cases(kin, x):
    """name -> (C inputs, NumPy function of those inputs -> (values, status, leg, limit))."""
    pose, q, prev = x["pose"], x["q"], x["previous"]
    qp = np.where(np.isfinite(x["q_of_pose"]), x["q_of_pose"], kin.HOME_ACTUATORS)
    pp = np.where(np.isfinite(x["q_of_pose"]), pose, kin.HOME_POSE)

    def res(f):
        def run(*a):
            r = f(*a)
            return (r.value,), r.status, r.leg, r.limit

        return run

    def plain(f):
        def run(*a):
            values = f(*a)
            values = values if isinstance(values, tuple) else (values,)
            n = a[0].shape[0]
            zeros = np.zeros(n, dtype=int)
            return tuple(np.asarray(v).reshape(n, -1) for v in values), zeros, zeros, zeros

        return run

    def joints(theta1, seed):
        r = kin.top_fk_joints(theta1, seed)
        return (r[1],), *r[2:]

    def top6(theta1, previous=None):
        r = kin.top_fk6(theta1, previous)
        return (r.value,), r.status, r.leg, r.limit

    return {
        "bottom_ik": ((pose[:, :3],), res(kin.bottom_ik)),
        "bottom_fk": ((q[:, :3],), res(kin.bottom_fk)),
        "bottom_fk_nearest": ((q[:, :3], prev[:, :3]), res(kin.bottom_fk)),
        "top_ik": ((pose[:, 3:],), res(kin.top_ik)),
        "top_ik_full": ((pose[:, 3:],), res(kin.top_ik_full)),
        "top_fk_joints": ((q[:, 3:], None), joints),
        "top_fk": ((q[:, 3:],), res(kin.top_fk)),
        "top_fk_nearest": ((q[:, 3:], prev[:, 3:]), res(kin.top_fk)),
        "top_fk6": ((q[:, 3:], None), top6),
        "parasitic": ((pose[:, 3:],), plain(kin.parasitic)),
        "ik": ((pose,), res(kin.ik)),
        "fk": ((q,), res(kin.fk)),
        "fk_nearest": ((q, prev), res(kin.fk)),
        "transform": ((pose,), plain(kin.transform)),
        "needle_tip": ((pose,), plain(kin.needle_tip)),
        "jacobian": ((qp, pp), plain(kin.jacobian)),
        "singularity": ((qp, pp), plain(lambda a, b: kin.jacobian(a, b)[2])),
    }


PERTURBATION = 1e-12  # relative; rows whose NumPy answer changes under it are ill-posed

# Newton from an estimate without a seed near the answer (top_fk_joints) is a search
# (an estimate, then a continuation whose stages may wander): on arbitrary actuator sets
# two backends that round differently can end in different places. It is compared
# strictly only on actuators that are the IK of a pose. Every other top FK solves
# globally (all real modes, then a rule), as NumPy does.
SEARCHES = {"top_fk_joints"}


def _sensitive(fn, inputs, ref, rng, tries=1):
    """Rows where NumPy's own status or values change when the inputs move by
    PERTURBATION (relative): Newton wandering on an unreachable input, a root pair about
    to merge. No backend can be asked to agree with another there."""
    values, status, leg, limit = ref
    n = status.shape[0]
    flag = np.zeros(n, dtype=bool)
    for _ in range(tries):
        moved = [
            None if a is None else a * (1.0 + PERTURBATION * rng.standard_normal(a.shape))
            for a in inputs
        ]
        v2, s2, l2, m2 = fn(*moved)
        flag |= (s2 != status) | (l2 != leg) | (m2 != limit)
        ok = (s2 == 0) & (status == 0)
        for a, b in zip(values, v2, strict=True):
            a, b = np.asarray(a, float).reshape(n, -1), np.asarray(b, float).reshape(n, -1)
            err = np.abs(a - b) / np.maximum(1.0, np.abs(a))
            flag |= ok & (np.nan_to_num(err, nan=1.0).max(-1) > 1e-6)
    return flag


def reference(kin, rng, n, sensitivity=True):
    """NumPy's answers on n random rows, computed once for several C builds:
    {"inputs": random_inputs(...), "cases": {name: (C inputs, (values, status, leg,
    limit), ill-posed rows)}}."""
    x = random_inputs(kin, rng, n)
    cases = {}
    for name, (inputs, fn) in _numpy_cases(kin, x).items():
        ref = fn(*inputs)
        ill = _sensitive(fn, inputs, ref, rng) if sensitivity else np.zeros(n, dtype=bool)
        cases[name] = (inputs, ref, ill)
    return {"inputs": x, "cases": cases}


def compare(c, kin, rng, n, ref=None):
    """Run every public C function and its NumPy counterpart on n random rows.

    Returns {function: counts} with, over the rows that are not ill-posed
    (``_sensitive``, counted in "ill_posed"): "max_rel" (rel_error where both solved;
    for the SEARCHES only on actuators that are the IK of a pose), "max_normwise"
    (normwise_error over the same rows), "status_mismatch"
    (rows whose (status, leg, limit) differ), "mismatch_from_ik" (the same on
    actuators that are the IK of a pose), "c_only" / "numpy_only" (rows only one
    backend solved), "ok_rows". "bottom_fk_all" compares the sets of real modes.
    """
    ref = ref if ref is not None else reference(kin, rng, n)
    from_ik = np.isfinite(ref["inputs"]["q_of_pose"]).all(-1)
    report = {}
    for name, (inputs, (values, status, leg, limit), ill) in ref["cases"].items():
        n = status.shape[0]
        b = c.batch(name, *inputs)
        same = (b.status == status) & (b.leg == leg) & (b.limit == limit)
        ok = (b.status == 0) & (status == 0) & ~ill
        judged = ok & from_ik if name in SEARCHES else ok
        real_out = [v for v in b.values if v.dtype != np.intc]
        pairs = [
            (cv[judged], np.asarray(nv).reshape(n, -1)[judged])
            for cv, nv in zip(real_out, values, strict=True)
        ]
        report[name] = {
            "max_rel": max(rel_error(*p) for p in pairs),
            "max_normwise": max(normwise_error(*p) for p in pairs),
            "status_mismatch": int((~same & ~ill).sum()),
            "mismatch_from_ik": int((~same & ~ill & from_ik).sum()),
            "c_only": int(((b.status == 0) & (status != 0) & ~ill).sum()),
            "numpy_only": int(((b.status != 0) & (status == 0) & ~ill).sum()),
            "ok_rows": int(ok.sum()),
            "ill_posed": int(ill.sum()),
        }
    report["bottom_fk_all"] = _compare_all_modes(c, kin, ref["inputs"]["q"][:, :3])
    report["top_fk_all"] = compare_top_modes(c, kin, ref["inputs"]["q"][:, 3:])
    return report


def _compare_all_modes(c, kin, d):
    """Every real mode: same count per row, each C mode next to one NumPy mode."""
    b = c.batch("bottom_fk_all", d)
    poses, valid, status = kin.bottom_fk_all(d)
    n = d.shape[0]
    count = valid.sum(-1)
    ok = (b.status == 0) & (status == 0)
    mismatch = int(((b.status != 0) != (status != 0)).sum())
    mismatch += int((ok & (b.values[1][:, 0] != count)).sum())
    worst = worst_norm = 0.0
    cp = b.values[0].reshape(n, -1, 3)
    for i in np.flatnonzero(ok & (b.values[1][:, 0] == count)):
        ref = poses[i][valid[i]]
        for p in cp[i, : b.values[1][i, 0]]:
            j = int(np.argmin([rel_error(p, r) for r in ref]))
            worst = max(worst, rel_error(p, ref[j]))
            worst_norm = max(worst_norm, normwise_error(p[None], ref[j][None]))
    return {
        "max_rel": worst,
        "max_normwise": worst_norm,
        "status_mismatch": mismatch,
        "ok_rows": int(ok.sum()),
    }


def _wrapped_gap(a, b):
    """For each row of a (n, 3): the max-norm wrapped distance to the nearest row of b."""
    if len(b) == 0:
        return np.full(len(a), np.inf)
    d = np.abs((a[:, None] - b[None] + np.pi) % (2 * np.pi) - np.pi).max(-1)
    return d.min(-1)


TOP_MODES_TOL = 1e-7  # rad: a C mode and a NumPy mode this close are one mode


def compare_top_modes(c, kin, theta1, tol=TOP_MODES_TOL):
    """C top_fk_all against NumPy's top_fk_modes, as sets of passive angles.

    Counts rows whose status differs ("status_mismatch") or whose mode count differs
    ("count_mismatch"), C modes with no NumPy mode within tol (rad, wrapped; "c_extra")
    and NumPy modes with no C mode ("c_missing"). A C mode NumPy lacks that closes the
    loop closures D_ij to TOP_RESIDUAL_TOL in NumPy's own kernel is a mode NumPy missed
    ("numpy_missed", its row not a count mismatch), not a C error. "max_normwise": the
    worst pose error of matched modes."""
    b = c.batch("top_fk_all", theta1)
    m = kin.top_fk_modes(theta1)
    n = theta1.shape[0]
    ok = (b.status == 0) & (m.status == 0)
    c_count = b.values[3][:, 0]
    out = {"status_mismatch": int((b.status != m.status).sum()), "ok_rows": int(ok.sum())}
    counts = {"count_mismatch": 0, "c_extra": 0, "c_missing": 0, "numpy_missed": 0}
    worst = worst_pose = 0.0
    ct2 = b.values[1].reshape(n, -1, 3)
    cp = b.values[0].reshape(n, -1, 3)
    for i in np.flatnonzero(ok):
        mine, theirs = ct2[i, : c_count[i]], m.theta2[i][m.valid[i]]
        g1, g2 = _wrapped_gap(mine, theirs), _wrapped_gap(theirs, mine)
        extra = g1 > tol
        if extra.any():
            th1 = np.broadcast_to(theta1[i], mine[extra].shape)
            closes = np.abs(kin.top_constraints(th1, mine[extra]).D).max(-1)
            true = closes <= kin.TOP_RESIDUAL_TOL
            counts["numpy_missed"] += int(true.sum())
            counts["c_extra"] += int((~true).sum())
            extra[extra] = ~true
        counts["c_missing"] += int((g2 > tol).sum())
        missed = int((g1 > tol).sum()) - int(extra.sum())
        counts["count_mismatch"] += int(c_count[i] - missed != len(theirs))
        worst = max(worst, float(g1[~(g1 > tol)].max(initial=0.0)))
        for p, t in zip(cp[i, : c_count[i]][g1 <= tol], mine[g1 <= tol], strict=True):
            j = int(np.argmin(_wrapped_gap(theirs, t[None])))
            worst_pose = max(worst_pose, normwise_error(p[None], m.poses[i][m.valid[i]][j][None]))
    out.update(counts, max_gap=worst, max_normwise=worst_pose, max_rel=worst_pose)
    return out


def check(folder, kin, rng, n):
    """``kinegen build``'s C check: compile (double) and compare every function with
    NumPy on n random rows; "failed" when an error exceeds 1e-11 (normwise) or a
    status differs where the answer is well posed (see ``compare``)."""
    import tempfile

    folder = Path(folder)
    folder = folder / "c" if (folder / "c").is_dir() else folder
    if find_compiler() is None:
        return {"skipped": "no C compiler"}
    with tempfile.TemporaryDirectory(prefix="kinegen-c-") as tmp:
        c = load(compile_shared(folder, tmp), geometry_name(folder))
        report = compare(c, kin, rng, n)
    out, failed = {}, False
    for name, r in report.items():
        mismatches = r.get("mismatch_from_ik", 0) if name in SEARCHES else r["status_mismatch"]
        out[f"{name}: max error (normwise)"] = r["max_normwise"]
        out[f"{name}: status mismatches"] = mismatches
        limit = 1e-11
        if name == "top_fk_all":  # the sets of modes
            mismatches += r["count_mismatch"] + r["c_extra"] + r["c_missing"]
            out[f"{name}: status mismatches"] = mismatches
            # every mode, those in a tight root cluster too (conditioned to ~1e-9 there,
            # 2e-9 seen): matched to TOP_MODES_TOL rad, their poses agree to the same
            limit = TOP_MODES_TOL
        failed |= r["max_normwise"] > limit or mismatches > 0
    out["failed"] = failed
    return out
