"""The generated C on its processor: build target/ for a Cortex-M, run rows under qemu.

    from kinegen import target
    elf = target.build("generated/paper_table1/c", tmp_path, "m4")    # Cortex-M4F, float
    out = target.run(elf, "m4", {"ik": (poses, None), "fk": (q, None)})
    out["ik"].status, out["ik"].instructions, out["ik"].values

``build`` runs the generated Makefile's ``target-elf`` (arm-none-eabi-gcc, newlib's
rdimon semihosting, target/startup.c and target/link.ld); ``run`` writes the rows to a
file, runs ``qemu-system-arm -icount shift=0`` on the machine of the target (m4:
mps2-an386, Cortex-M4F, float build; m7: mps2-an500, Cortex-M7 with double FPU, double
build) and reads status, leg, limit, instructions and outputs back (the row formats are
in the harness's header comment). Instructions are exact to about +-4 (the harness
counts SysTick edges and spins, see target/<name>_target.c).

``sample`` draws the rows of the target test and the benchmark: poses uniform over the
IK-valid workspace, denser near the lowest q_z, points just inside every edge of the
workspace found by bisection from home (stroke, reach, tilt, cone and active-angle
limits, and the working-mode boundaries det = 0: type-II singularities), and
adversarial rows (non-finite and huge inputs, actuators on and beyond the limits, random
actuators, bad ``previous``).
"""

import os
import shutil
import subprocess
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import cbuild

TARGETS = {
    "m4": {"machine": "mps2-an386", "real": "float", "cpu": "Cortex-M4F"},
    "m7": {"machine": "mps2-an500", "real": "double", "cpu": "Cortex-M7 (double FPU)"},
}
FUNCTIONS = list(cbuild.SPECS)  # the harness's function numbers, in this order
TOP_MODES_DEFAULT = 17  # TOP_POLY_DEGREE + 1: the top resultant's degree is 16 for every geometry
QEMU = "qemu-system-arm"
ARM_CC = "arm-none-eabi-gcc"
TIMEOUT = 600.0  # seconds of host time for one qemu run


class ToolMissing(RuntimeError):
    """arm-none-eabi-gcc (with newlib) or qemu-system-arm is not installed."""


class Rows(NamedTuple):
    status: np.ndarray
    leg: np.ndarray
    limit: np.ndarray
    instructions: np.ndarray
    values: np.ndarray  # (n, outputs) float64; NaN where the C left an output unwritten


def missing_tools():
    """The tools the target test needs that are not on PATH (empty: all there)."""
    return [t for t in (ARM_CC, QEMU, "make") if shutil.which(t) is None]


def outputs(name, modes, top_modes=TOP_MODES_DEFAULT):
    """Number of kg_real values the harness writes for function ``name``; ``modes``,
    ``top_modes``: the geometry's BOTTOM_MODES and TOP_MODES."""
    sizes = [s for _, s in cbuild.SPECS[name][1]]
    scale = {"M": modes, "T": top_modes}
    return sum(scale[s[0]] * int(s[2:]) if s[:2] in ("M*", "T*") else int(s) for s in sizes)


def build(c_folder, out_dir, target="m4", opt="-O2"):
    """Build the target test program of a generated C folder; returns the .elf path."""
    if target not in TARGETS:
        raise ValueError(f"target must be one of {sorted(TARGETS)}, not {target!r}")
    missing = missing_tools()
    if missing:
        raise ToolMissing(f"not installed: {', '.join(missing)} (.ci/install-toolchains.sh)")
    c_folder, out_dir = Path(c_folder).resolve(), Path(out_dir).resolve()
    build_dir = out_dir / f"target-{target}"
    cmd = ["make", "-s", "-C", str(c_folder), "target-elf", f"TARGET={target}"]
    cmd += [f"TARGET_BUILD={build_dir}", f"TARGET_OPT={opt}"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"target build failed:\n{' '.join(cmd)}\n{res.stdout}{res.stderr}")
    return build_dir / f"{cbuild.geometry_name(c_folder)}_target.elf"


def qemu_command(elf, target, args=()):
    machine = TARGETS[target]["machine"]
    semi = ",".join(["enable=on", "target=native", *(f"arg={a}" for a in args)])
    cmd = [QEMU, "-M", machine, "-nographic", "-monitor", "none", "-serial", "none"]
    return cmd + ["-icount", "shift=0", "-semihosting-config", semi, "-kernel", str(elf)]


def run(elf, target, calls, modes):
    """Run ``calls`` {function: (a (n, k), b (n, k) or None)} on the target, one row per
    call. Returns {function: Rows}. ``modes``: the geometry's BOTTOM_MODES."""
    real = np.float32 if TARGETS[target]["real"] == "float" else np.float64
    row_in = np.dtype([("fn", "<i4"), ("flags", "<i4"), ("a", real, 6), ("b", real, 6)])
    chunks, order = [], []
    for name, (a, b) in calls.items():
        with np.errstate(over="ignore"):  # 1e308 -> inf in float: intended
            a = np.atleast_2d(np.asarray(a, dtype=float)).astype(real)
            b = None if b is None else np.atleast_2d(np.asarray(b, dtype=float)).astype(real)
        rows = np.zeros(a.shape[0], dtype=row_in)
        rows["fn"] = FUNCTIONS.index(name)
        rows["a"][:, : a.shape[1]] = a
        if b is None:
            rows["flags"] = 1
        else:
            rows["b"][:, : b.shape[1]] = b
        chunks.append(rows)
        order.append((name, a.shape[0]))
    workdir = Path(elf).parent
    fin, fout = workdir / "target_in.bin", workdir / "target_out.bin"
    np.concatenate(chunks).tofile(fin)
    if fout.exists():
        fout.unlink()
    cmd = qemu_command(Path(elf).resolve(), target, ["harness", fin.name, fout.name])
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=workdir, timeout=TIMEOUT)
    if res.returncode != 0:
        raise RuntimeError(f"target run failed ({res.returncode}):\n{' '.join(cmd)}\n{res.stdout}")
    raw, pos, out = fout.read_bytes(), 0, {}
    for name, n in order:
        k = outputs(name, modes)
        rec = np.dtype([("head", "<i4", 4), ("v", real, k)])
        r = np.frombuffer(raw, dtype=rec, count=n, offset=pos)
        pos += n * rec.itemsize
        head = r["head"].astype(int)
        out[name] = Rows(head[:, 0], head[:, 1], head[:, 2], head[:, 3], r["v"].astype(np.float64))
    if pos != len(raw):
        raise RuntimeError(f"target output has {len(raw)} bytes, expected {pos}")
    return out


# ---------------------------------------------------------------- rows
PILOT_BOX = np.array([200.0, 200.0, 1.2, 200.0, 0.8, 0.8])  # around home: beyond any reach


def _valid(kin, pose):
    return kin.ik(pose).status == 0


def _uniform_valid(kin, rng, n, low, high):
    """n IK-valid poses uniform in the box [low, high] (rejection)."""
    got = []
    for _ in range(200):
        p = rng.uniform(low, high, (max(4 * n, 1000), 6))
        got.append(p[_valid(kin, p)])
        if sum(len(g) for g in got) >= n:
            break
    return np.concatenate(got)[:n]


def _edges(kin, rng, n, depth=40):
    """n poses just inside the workspace's edge: bisection from home along random
    directions (in the box's units) to where IK stops being OK, then the last OK point
    and points 1e-3, 1e-6 of the ray's length further in. Returns (poses, status just
    outside) so the caller can tell limits from singular boundaries."""
    home = np.asarray(kin.HOME_POSE, dtype=float)
    d = rng.standard_normal((n, 6))
    d[rng.random(n) < 0.5, :3] = 0.0  # half the rays move the top only, some the bottom only
    d[rng.random(n) < 0.25, 3:] = 0.0
    d = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300) * PILOT_BOX
    lo, hi = np.zeros(n), np.ones(n)
    for _ in range(depth):
        mid = 0.5 * (lo + hi)
        ok = _valid(kin, home + mid[:, None] * d)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    outside = kin.ik(home + hi[:, None] * d)
    inside = (0.0, 1e-6, 1e-3)  # of the ray's length in from the last OK point
    poses = [home + (lo * (1.0 - f))[:, None] * d for f in inside]
    depth = np.repeat(inside, n)
    return np.concatenate(poses), np.tile(outside.status, 3), np.tile(outside.limit, 3), depth


def workspace(kin, rng, n):
    """The workspace sample: {"pose", "q", "edge_status", "edge_limit", "edge_depth"}
    (rows: n uniform, n // 4 in the lowest tenth of q_z, about n // 2 at the edges;
    edge_status/limit: IK's status just beyond the edge, -1 off the edges; edge_depth:
    how far in from the edge, as a fraction of the ray from home, inf off the edges)."""
    home = np.asarray(kin.HOME_POSE, dtype=float)
    pilot = _uniform_valid(kin, rng, 4000, home - PILOT_BOX, home + PILOT_BOX)
    low, high = pilot.min(0), pilot.max(0)
    pad = 0.05 * (high - low)
    low, high = low - pad, high + pad
    uniform = _uniform_valid(kin, rng, n, low, high)
    qz_top = low[3] + 0.1 * (high[3] - low[3])
    low_qz = _uniform_valid(kin, rng, n // 4, low, np.r_[high[:3], qz_top, high[4:]])
    edge, edge_status, edge_limit, edge_depth = _edges(kin, rng, max(n // 6, 1))
    keep = _valid(kin, edge)
    pose = np.concatenate([uniform, low_qz, edge[keep]])
    status = np.r_[np.full(len(uniform) + len(low_qz), -1), edge_status[keep]]
    limit = np.r_[np.full(len(uniform) + len(low_qz), -1), edge_limit[keep]]
    depth = np.r_[np.full(len(uniform) + len(low_qz), np.inf), edge_depth[keep]]
    return {
        "pose": pose,
        "q": kin.ik(pose).value,
        "edge_status": status,
        "edge_limit": limit,
        "edge_depth": depth,
    }


HOSTILE = (np.nan, np.inf, -np.inf, 1e308, -1e308, 1e-310, -0.0, 1e10)


def adversarial(kin, rng, n_random):
    """Hostile rows: {"pose", "q", "previous"} with as many rows each. Non-finite, huge
    and subnormal values in each input position of a valid row, actuators exactly on,
    just beyond and far beyond each limit, theta_i1 = 0, random actuators over the
    limits (n_random; FK searches from anywhere), and previous poses that are far,
    huge, non-finite or of the other assembly mode."""
    home = np.asarray(kin.HOME_POSE, dtype=float)
    q_home = np.asarray(kin.HOME_ACTUATORS, dtype=float)
    lo = np.r_[kin.STROKE_MIN, [kin.THETA_MIN] * 3]
    hi = np.r_[kin.STROKE_MAX, [kin.THETA_MAX] * 3]
    poses, qs, prevs = [], [], []
    for j in range(6):
        for v in HOSTILE:
            p, q = home.copy(), q_home.copy()
            p[j], q[j] = v, v
            poses.append(p), qs.append(q), prevs.append(home)
            prevs.append(p), poses.append(home), qs.append(q_home)  # a bad previous
        for v in (lo[j], hi[j], 0.0):
            for f in (0.0, 1e-6, -1e-6, 1e-3, -1e-3):
                q = q_home.copy()
                q[j] = v + f * (hi[j] - lo[j])
                qs.append(q), poses.append(home), prevs.append(home)
    q_rand = rng.uniform(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo), (n_random, 6))
    q_rand[: n_random // 4, 3] = 0.0  # theta_11 = 0 (issue 9's slow row)
    p_rand = home + rng.uniform(-PILOT_BOX, PILOT_BOX, (n_random, 6))
    far = home + rng.uniform(-PILOT_BOX, PILOT_BOX, (n_random, 6)) * 3.0
    pose = np.concatenate([np.array(poses), p_rand])
    q = np.concatenate([np.array(qs), q_rand])
    previous = np.concatenate([np.array(prevs), far])
    return {"pose": pose, "q": q, "previous": previous}


def calls(kin, rows, tracking=None):
    """{function: (a, b)} for every public function over rows {"pose", "q", "previous"}:
    pose inputs from "pose", actuators from "q", previous from "previous"."""
    pose, q, prev = rows["pose"], rows["q"], rows["previous"]
    return {
        "bottom_ik": (pose[:, :3], None),
        "bottom_fk_all": (q[:, :3], None),
        "bottom_fk": (q[:, :3], None),
        "bottom_fk_nearest": (q[:, :3], prev[:, :3]),
        "top_ik": (pose[:, 3:], None),
        "top_ik_full": (pose[:, 3:], None),
        "top_fk_joints": (q[:, 3:], None),
        "top_fk_all": (q[:, 3:], None),
        "top_fk": (q[:, 3:], None),
        "top_fk_nearest": (q[:, 3:], prev[:, 3:]),
        "top_fk6": (q[:, 3:], prev[:, 3:]),
        "parasitic": (pose[:, 3:], None),
        "ik": (pose, None),
        "fk": (q, None),
        "fk_nearest": (q, prev),
        "transform": (pose, None),
        "needle_tip": (pose, None),
        "jacobian": (q, pose),
        "singularity": (q, pose),
    }


def host(c, name, a, b):
    """The same rows through a host build ``c`` (cbuild.CKinematics): Rows without
    instruction counts (-1), values flattened as the harness writes them."""
    inputs = [a] if len(cbuild.SPECS[name][0]) == 1 else [a, b]
    r = c.batch(name, *inputs)
    values = np.concatenate([v.reshape(v.shape[0], -1).astype(float) for v in r.values], axis=1)
    return Rows(r.status, r.leg, r.limit, np.full(r.status.shape, -1), values)


def closure(kin, q, pose):
    """Loop-closure residuals of whole-robot answers, independent of the assembly mode
    (NumPy, double): bottom max_i ||c_i|^2 - rho_i^2| / (2 rho_i ~ 2 |d|-scale) as mm
    via |F| / (2 L_1), and top max_i |cos(theta_i1 + o_i + elev_i) - k1_i| (the
    closed-form IK's equation, either branch; theta_i1 + o_i the physical angle).
    Returns (bottom (n,), top (n,)); NaN for non-finite rows."""
    q, pose = np.atleast_2d(q), np.atleast_2d(pose)
    with np.errstate(invalid="ignore", over="ignore"):
        f, _ = kin.bottom_residual(q[:, :3], pose[:, :3])
        k1, _, elev, _, _ = kin.top_ik_terms(pose[:, 3:])
        top = np.abs(np.cos(q[:, 3:] + kin.ACTIVE_ZERO + elev) - k1).max(-1)
    return np.abs(f).max(-1) / (2.0 * kin.L_1), top


def summary(rows):
    """{function: (calls, mean, worst) instructions}."""
    return {
        name: (len(r.instructions), float(np.mean(r.instructions)), int(np.max(r.instructions)))
        for name, r in rows.items()
        if len(r.instructions)
    }


def ci_requires_tools():
    """True when a missing toolchain must fail the tests instead of skipping them."""
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")
