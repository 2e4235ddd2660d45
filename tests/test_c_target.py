"""The generated C on its processor: target/ built for a Cortex-M4F (float) and a
Cortex-M7 with double FPU (double), run under qemu-system-arm, row by row against the
host build of the same scalar type (gcc, x86-64).

Rows: the whole-workspace sample and the adversarial rows of ``kinegen.target``
(every public function on each; every other row on the Cortex-M7). Demanded, per function:
- the same (status, leg, limit) as the host, except for three documented reasons
  (newlib's libm is not glibc's: results differ by an ulp or two, and only rows that
  such a difference can decide may differ): the row is ill-posed for the scalar type
  (the host's own answer changes when the inputs move by ULPS units in the last place);
  the row lies within 1e-6 (of the ray from home) of the workspace's edge, closer than
  the float answer's own error, or near a type-II singularity (a determinant below
  SINGULAR_NEAR of its home value), where float cannot resolve the assembly mode; or
  the function is a search (FK with no previous state, or any FK of actuators that are
  not the IK of a pose). Every row the target
  alone solves must still close the loops;
- the same values within the scalar type's bound where both solve;
- every OK forward answer closes the loops (``target.closure``, NumPy in double);
- outputs untouched (NaN) on failure, as the header promises;
- and `make target-test` (the self-test a user runs) passes.
Without arm-none-eabi-gcc or qemu-system-arm the module skips, except under CI=true,
where it fails (CI installs both with .ci/install-toolchains.sh).
"""

import shutil

import numpy as np
import pytest

from kinegen import cbuild, paths, target
from kinegen.robot import Robot

FOLDER = paths.GENERATED / "paper_table1" / "c"
N_WORKSPACE = 1200
N_RANDOM = 300
M7_STRIDE = 2  # the Cortex-M7 (double) runs every other row of the sample
SINGULAR_NEAR = 3e-3
MEAN_SLACK = 0.25  # the header's counts against this sample (see _against_header)
WORST_SLACK = 1.10
ULPS = 64  # the perturbation of an ill-posed row, in eps: about the float FK's own error
# Normwise bound of target vs host where both solve and the row is well posed. Float:
# twice test_c_backend's float-vs-NumPy bounds; double: 1e-9 (libm ulps amplified by the
# conditioning of the FK near the edges).
VALUE_TOL = {"float": 4e-3, "double": 1e-9}
# Loop closure of every OK forward answer: bottom in mm, top dimensionless (target.closure).
CLOSURE_TOL = {"float": (2e-3, 1e-5), "double": (1e-8, 1e-12)}
# Functions that write outputs on some failures (header): dets on SINGULAR, iterations.
PARTIAL = {"jacobian", "top_fk_joints"}
# Searches from no previous state (Newton from an estimate, then a continuation): where
# they end depends on every rounding on the way (issue 8 replaces them).
NO_PREVIOUS = {"fk", "top_fk", "top_fk_joints"}
FORWARD = {
    "fk": "both",
    "fk_nearest": "both",
    "bottom_fk": "bottom",
    "bottom_fk_nearest": "bottom",
    "top_fk": "top",
    "top_fk_nearest": "top",
}


@pytest.fixture(scope="module")
def tools():
    missing = target.missing_tools()
    if missing:
        msg = f"target toolchain missing: {', '.join(missing)} (.ci/install-toolchains.sh)"
        if target.ci_requires_tools():
            pytest.fail(msg)
        pytest.skip(msg)


@pytest.fixture(scope="module")
def rows(tools):
    kin = Robot.default().kin
    rng = np.random.default_rng(14)
    ws = target.workspace(kin, rng, N_WORKSPACE)
    adv = target.adversarial(kin, rng, N_RANDOM)
    tracking = rng.normal(0.0, [0.5, 0.5, 0.005, 0.5, 0.005, 0.005], ws["pose"].shape)
    data = {
        "pose": np.concatenate([ws["pose"], adv["pose"]]),
        "q": np.concatenate([ws["q"], adv["q"]]),
        "previous": np.concatenate([ws["pose"] + tracking, adv["previous"]]),
    }
    n_adv = len(adv["pose"])
    from_ik = np.r_[np.ones(len(ws["pose"]), bool), np.zeros(n_adv, bool)]
    at_edge = np.r_[ws["edge_depth"] <= 1e-6, np.zeros(n_adv, bool)]
    # Near a type-II singularity (bottom or top det below SINGULAR_NEAR of home's, NumPy
    # double) float cannot resolve the assembly mode: a refusal there is right.
    with np.errstate(all="ignore"):
        home = kin.jacobian(kin.HOME_ACTUATORS[None], kin.HOME_POSE[None])[2][0]
        dets = kin.jacobian(data["q"], data["pose"], nan_rows=True)[2]  # failed rows: NaN
        near = np.abs(dets[:, [0, 2]] / home[[0, 2]]) < SINGULAR_NEAR
    at_edge |= from_ik & near.any(-1)
    return kin, data, from_ik, at_edge


def _pose_of(name, kin, data, values):
    """Whole-robot (q, pose) of a forward answer: the other module from the input row."""
    q, pose = data["q"].copy(), data["pose"].copy()
    part = FORWARD[name]
    if part == "both":
        pose = values[:, :6]
    elif part == "bottom":
        pose[:, :3] = values[:, :3]
        pose[:, 3:] = kin.HOME_POSE[3:]
        q[:, 3:] = kin.HOME_ACTUATORS[3:]
    else:
        pose[:, 3:] = values[:, :3]
        pose[:, :3] = kin.HOME_POSE[:3]
        q[:, :3] = kin.HOME_ACTUATORS[:3]
    return q, pose


def _ill_posed(c, name, a, b, ref, eps, rng, tries=6):
    """Rows whose host answer (status or values beyond the bound) changes when every
    input moves by ULPS units in the last place."""
    flag = np.zeros(ref.status.shape, dtype=bool)
    for _ in range(tries):
        move = [
            None if x is None else x * (1.0 + ULPS * eps * rng.uniform(-1.0, 1.0, x.shape))
            for x in (a, b)
        ]
        r = target.host(c, name, *move)
        flag |= (r.status != ref.status) | (r.leg != ref.leg) | (r.limit != ref.limit)
        ok = (r.status == 0) & (ref.status == 0)
        scale = np.maximum(1.0, np.nan_to_num(np.abs(ref.values), nan=0.0).max(-1))
        err = np.nan_to_num(np.abs(r.values - ref.values), nan=0.0).max(-1) / scale
        flag |= ok & (err > 0.1 * VALUE_TOL["float" if eps > 1e-10 else "double"])
    return flag


@pytest.mark.parametrize("which", ["m4", "m7"])
def test_target_matches_host(rows, which, tmp_path):
    kin, data, from_ik, at_edge = rows
    if which == "m7":  # every other row: the double target costs twice the float's time
        data = {k: v[::M7_STRIDE] for k, v in data.items()}
        from_ik, at_edge = from_ik[::M7_STRIDE], at_edge[::M7_STRIDE]
    real = target.TARGETS[which]["real"]
    eps = float(np.finfo(np.float32 if real == "float" else np.float64).eps)
    host = cbuild.load(cbuild.compile_shared(FOLDER, tmp_path, real=real), "paper_table1")
    elf = target.build(FOLDER, tmp_path, which)
    calls = target.calls(kin, data)
    out = target.run(elf, which, calls, kin.POLY_DEGREE + 1)
    rng = np.random.default_rng(9)
    lines, problems = [], []
    for name, (a, b) in calls.items():
        t, h = out[name], target.host(host, name, a, b)
        if name == "top_fk_all":
            t = t._replace(values=_match_modes(t.values, h.values))
        n = len(h.status)
        assert len(t.status) == n and np.all(t.instructions > 0), name
        assert set(np.unique(t.status)) <= set(range(8)), name
        same = (t.status == h.status) & (t.leg == h.leg) & (t.limit == h.limit)
        ill = _ill_posed(host, name, a, b, h, eps, rng)
        both = (t.status == 0) & (h.status == 0) & ~ill
        search = np.zeros(n, dtype=bool)
        if name in cbuild.SEARCHES:  # a search from anywhere may end at another solution
            both &= from_ik
            search = ~from_ik | (name in NO_PREVIOUS)
        # The documented reasons a status may differ (module docstring).
        reason = ill | at_edge | search
        tv, hv = t.values[both], h.values[both]
        diff = np.abs(tv - hv)
        diff[(np.isnan(tv) & np.isnan(hv)) | (tv == hv)] = 0.0  # unused slots, equal infs
        diff[np.isnan(diff)] = np.inf
        scale = np.maximum(1.0, np.nan_to_num(np.abs(hv)).max(-1, initial=0.0))
        err = diff.max(-1, initial=0.0) / scale
        worst = float(err.max(initial=0.0))
        differs = ~same
        lines.append(
            f"{which} {name:18s} rows {n} status differs {int(differs.sum())} (ill-posed "
            f"{int((differs & ill).sum())}, at an edge or singular "
            f"{int((differs & at_edge & ~ill).sum())}, "
            f"search {int((differs & search & ~ill & ~at_edge).sum())}; target alone OK "
            f"{int((differs & (t.status == 0)).sum())}) worst {worst:.1e}"
        )
        if np.any(differs & ~reason):
            problems.append(
                f"{name}: status differs on rows {np.flatnonzero(differs & ~reason)[:8]}"
            )
        if worst > VALUE_TOL[real]:
            problems.append(f"{name}: values differ by {worst:.2e} (bound {VALUE_TOL[real]})")
        if name not in PARTIAL:
            untouched = np.isnan(t.values[t.status != 0]).all()
            if not untouched:
                problems.append(f"{name}: outputs written on failure")
        if name in FORWARD:
            ok = t.status == 0
            q, pose = _pose_of(name, kin, data, t.values)
            bottom, top = target.closure(kin, q[ok], pose[ok])
            tol_b, tol_t = CLOSURE_TOL[real]
            bad = (bottom > tol_b) | (top > tol_t)
            if np.any(bad):
                rows_bad = np.flatnonzero(ok)[bad]
                problems.append(
                    f"{name}: OK answers that do not close the loops on rows {rows_bad[:8]} "
                    f"(bottom {bottom.max():.2e} mm, top {top.max():.2e})"
                )
    problems += _against_header(which, out, from_ik)
    print("\n".join(lines))
    assert not problems, "\n".join(problems)


def _match_modes(tv, hv, modes=target.TOP_MODES_DEFAULT):
    """top_fk_all's rows with the target's modes reordered to the host's (each host mode
    with the nearest target mode by passive angles): the list is a set, and an ulp of
    libm can change which start reaches a mode first."""
    tv = tv.copy()
    for i in range(tv.shape[0]):
        n_t, n_h = tv[i, 7 * modes], hv[i, 7 * modes]
        if not (np.isfinite(n_t) and n_t == n_h):
            continue
        n = int(n_t)
        poses, th2 = (
            tv[i, : 3 * modes].reshape(modes, 3),
            tv[i, 3 * modes : 6 * modes].reshape(modes, 3),
        )
        acc = tv[i, 6 * modes : 7 * modes]
        ref = hv[i, 3 * modes : 6 * modes].reshape(modes, 3)[:n]
        gap = np.abs((th2[:n, None] - ref[None] + np.pi) % (2 * np.pi) - np.pi).max(-1)
        order = np.argmin(gap, axis=0)  # for each host mode, the nearest target mode
        if len(set(order.tolist())) != n:
            continue
        tv[i, : 3 * n] = poses[order].ravel()
        tv[i, 3 * modes : 3 * modes + 3 * n] = th2[order].ravel()
        tv[i, 6 * modes : 6 * modes + n] = acc[order]
    return tv


def _against_header(which, out, from_ik):
    """The instruction counts the header states (benchmarks/bench_target.py --write) must
    still hold: this smaller sample's worst within WORST_SLACK of the stated worst (not
    for the searches, whose tail a new sample can always extend) and its workspace mean
    within MEAN_SLACK of the stated mean."""
    from kinegen.backends.target_counts import COUNTS

    stated = COUNTS.get(Robot.default().geometry.sha256)
    redo = "re-measure: python benchmarks/bench_target.py --write; kinegen generate --force"
    if stated is None:
        return [f"no instruction counts stated for the default geometry ({redo})"]
    problems = []
    for name, r in out.items():
        mean, _, worst = stated[which][name]
        got_mean, got_worst = float(r.instructions[from_ik].mean()), int(r.instructions.max())
        if abs(got_mean - mean) > MEAN_SLACK * mean:
            problems.append(f"{which} {name}: mean {got_mean:.0f}, header says {mean} ({redo})")
        if name not in NO_PREVIOUS and got_worst > WORST_SLACK * worst:
            problems.append(f"{which} {name}: worst {got_worst}, header says {worst} ({redo})")
    return problems


def test_make_target_test(tools, tmp_path):
    """The self-test a user runs: `make target-test` in a copy of the generated folder."""
    folder = tmp_path / "c"
    shutil.copytree(FOLDER, folder)
    import subprocess

    res = subprocess.run(["make", "-s", "target-test"], cwd=folder, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "PASS" in res.stdout and "IK-valid poses" in res.stdout, res.stdout
