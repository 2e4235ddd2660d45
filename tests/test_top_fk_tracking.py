"""The top FK's tracking fast path (issue 8): Newton from the previous state, answering
only where its certificate proves the global answer. Compared against the global solve
(_top_fk6_global: every real mode from the resultant, then the nearest), in NumPy and
in the generated C (double and float).

- Tracking sequences through the whole workspace (previous = the last answer, steps of
  a 1 kHz loop): wherever the fast path answers, it is the global answer.
- Previous states near every mode, working or not: the same.
- Midway between two close modes the certificate must decline (by its own argument:
  the other mode is at least L_2 sin(R / 2) away, so a previous state at half
  that distance from both can never pass), and the global solve decides.
"""

import numpy as np
import pytest

from kinegen import cbuild, paths
from kinegen import reference as ref
from kinegen.plain.top_fk import top_fk6_global
from kinegen.plain.top_terms import top_pose6_principal
from kinegen.plain.top_tracking import top_tracked
from kinegen.robot import Robot

FOLDER = paths.GENERATED / "paper_table1" / "c"


@pytest.fixture(scope="module")
def setup():
    robot = Robot.default()
    kin = robot.kin
    rng = np.random.default_rng(21)
    pose = np.concatenate(
        [ref.sample_top_workspace(robot, n, rng, r) for r, n in (("uniform", 300), ("low", 60))]
    )
    # Tracking sequences: 30 steps from each start along a random direction, a 1 kHz
    # tick of 50 mm/s and 0.5 rad/s.
    steps = rng.normal(0.0, [0.05, 0.0005, 0.0005], (len(pose), 3))
    path = pose[:, None, :] + np.arange(30)[None, :, None] * steps[:, None, :]
    path = path.reshape(-1, 3)
    th1 = kin.top_ik(path)
    keep = th1.status == 0
    return robot, path[keep], th1.value[keep]


def _modes_near(kin, theta1, rng, per=2):
    """(theta1, previous) with previous 0.3 mm / 0.002 rad from every mode of a few rows."""
    m = kin.top_fk_modes(theta1)
    rows, prevs = [], []
    for i in range(theta1.shape[0]):
        for p in m.poses[i][m.valid[i]]:
            for _ in range(per):
                rows.append(theta1[i])
                prevs.append(p + rng.normal(0.0, [0.3, 0.002, 0.002]))
    return np.array(rows), np.array(prevs)


def test_numpy_fast_path_is_the_global_answer(setup):
    robot, path, th1 = setup
    kin = robot.kin
    # previous = the pose one tick before (the sequence's own previous point)
    prev = np.roll(path, 1, axis=0)
    prev[::30] = path[::30]
    _, fast, _, _ = top_tracked(kin, th1, prev)
    got = kin.top_fk6(th1, prev)
    want = top_fk6_global(kin, th1, prev, True)
    assert fast.mean() > 0.8, fast.mean()  # the fast path does answer while tracking
    np.testing.assert_array_equal(got.status, want.status)
    ok = got.status == 0
    assert np.abs(got.value[ok] - want.value[ok]).max() < 1e-7  # the global mode: to 1e-9 rad
    rng = np.random.default_rng(5)
    rows, prevs = _modes_near(kin, th1[::97], rng)
    _, fast, _, _ = top_tracked(kin, rows, prevs)
    got, want = kin.top_fk6(rows, prevs), top_fk6_global(kin, rows, prevs, True)
    np.testing.assert_array_equal(got.status, want.status)
    ok = got.status == 0
    assert np.abs(got.value[ok] - want.value[ok]).max() < 1e-7  # the global mode: to 1e-9 rad
    assert fast.any() and not fast.all()


def test_numpy_fast_path_declines_between_close_modes(setup):
    robot, _, th1 = setup
    kin = robot.kin
    m = kin.top_fk_modes(th1[::7])
    rows, prevs = [], []
    for i in range(m.valid.shape[0]):
        p6, poses = m.pose6[i][m.valid[i]], m.poses[i][m.valid[i]]
        for a in range(len(p6)):
            d = kin.top_distance(p6, p6[a])
            d[a] = np.inf
            b = int(np.argmin(d))
            if d[b] < 100.0:  # two modes within 10 mm: previous at their midpoint
                rows.append(th1[::7][i])
                prevs.append(0.5 * (poses[a] + poses[b]))
    assert len(rows) >= 10
    _, fast, _, _ = top_tracked(kin, np.array(rows), np.array(prevs))
    assert not fast.any()


@pytest.mark.skipif(cbuild.find_compiler() is None, reason="no C compiler found")
@pytest.mark.parametrize("real", ["double", "float"])
def test_c_fast_path_is_the_global_answer(setup, real, tmp_path):
    robot, path, th1 = setup
    kin = robot.kin
    c = cbuild.load(cbuild.compile_shared(FOLDER, tmp_path, real=real), "paper_table1")
    prev = np.roll(path, 1, axis=0)
    prev[::30] = path[::30]
    rng = np.random.default_rng(6)
    rows, prevs = _modes_near(kin, th1[::97], rng)
    tol = 1e-7 if real == "double" else 2e-3
    for a, b in ((th1, prev), (rows, prevs)):
        got = c.batch("top_fk6", a, b)
        want = top_fk6_global(kin, a, b, True)
        same = got.status == want.status
        if real == "float":
            # float refuses where the nearest mode may have a twin it does not resolve
            # (plain/top_fk.c: 78 of the 10,422 tracking rows, on a few sequences that
            # pass near a type-II singularity; 0 near the modes); elsewhere equal but
            # where float misses a mode (test_c_backend's bound)
            refused = ~same & np.isin(got.status, [kin.SINGULAR, kin.AMBIGUOUS])
            refused &= want.status == 0
            print(real, "refused", int(refused.sum()), "of", len(same))
            assert refused.mean() <= 0.01, refused.mean()
            same |= refused
        assert same.mean() >= (1.0 if real == "double" else 0.999), np.flatnonzero(~same)[:5]
        ok = (got.status == 0) & (want.status == 0)
        err = np.abs(got.values[0][ok] - want.value[ok]) / np.maximum(1.0, np.abs(want.value[ok]))
        err = err.max(-1)
        # Where C's answer differs, it may be a mode NumPy's global solve missed: then it
        # is a true solution (its IK gives theta1 back) nearer previous than NumPy's.
        idx = np.flatnonzero(ok)[err > tol]
        if idx.size:
            p6 = top_pose6_principal(kin, b[idx])
            back = kin.top_ik(got.values[0][idx][:, 2:5])
            true = (back.status == 0) & (np.abs(back.value - a[idx]).max(-1) < 1e-6)
            nearer = kin.top_distance(got.values[0][idx], p6) < kin.top_distance(
                want.value[idx], p6
            )
            missed = true & nearer
            print(real, "NumPy missed the nearest mode on", int(missed.sum()), "rows")
            assert missed.sum() <= 1e-3 * len(ok)
            err[np.flatnonzero(err > tol)[missed]] = 0.0
        if real == "double":
            assert err.max() < tol, err.max()
        else:
            # Float polishes each mode to |J^-1 D| <= 1e-4 rad: where the FK is ill-
            # conditioned (low q_z, near type II) that is 0.03 mm / 1e-3 rad (9 rows).
            assert (err > tol).mean() <= 2e-3 and err.max() < 0.05, np.sort(err)[-10:]


# A program around the float build's float-float residual (plain/top_ff.c, static: the
# generated file included whole): rows of theta1, cos2, sin2 (float) in, D from
# top_residual_ff and from the float kernel out.
RESIDUAL_MAIN = r"""
#include <stdio.h>
#include "paper_table1_kinematics.c"
int main(int argc, char **argv)
{
    FILE *in = fopen(argv[1], "rb"), *out = fopen(argv[2], "wb");
    float row[9];
    (void)argc;
    while (fread(row, sizeof(float), 9, in) == 9) {
        paper_table1_ff c1[3], s1[3];
        float cos1[3], sin1[3], D[3], Dk[3], J[9], det[1], res[16];
        int i, ok = 1;
        for (i = 0; i < 3; ++i) {
            ok = ok && paper_table1_ff_cos_sin(row[i], &c1[i], &s1[i]);
            cos1[i] = c1[i].hi + c1[i].lo;
            sin1[i] = s1[i].hi + s1[i].lo;
        }
        if (ok) {
            paper_table1_ff c2[3], s2[3];
            float cn[3], sn[3];
            for (i = 0; i < 3; ++i) {
                paper_table1_ff_unit(row[3 + i], row[6 + i], &c2[i], &s2[i]);
                cn[i] = c2[i].hi + c2[i].lo;
                sn[i] = s2[i].hi + s2[i].lo;
            }
            paper_table1_top_residual_ff(c1, s1, c2, s2, D);
            paper_table1_k_top_constraints_trig(cos1, sin1, cn, sn, Dk, J, det);
        }
        res[0] = (float)ok;
        for (i = 0; i < 3; ++i) {
            res[1 + i] = ok ? D[i] : 0.0f;
            res[4 + i] = ok ? Dk[i] : 0.0f;
        }
        for (i = 0; i < 9; ++i) {
            res[7 + i] = ok ? J[i] : 0.0f;
        }
        fwrite(res, sizeof(float), 16, out);
    }
    fclose(in);
    fclose(out);
    return 0;
}
"""


@pytest.mark.skipif(cbuild.find_compiler() is None, reason="no C compiler found")
def test_c_float_residual_is_within_its_bound(setup, tmp_path):
    """The float certificate's D (float-float, plain/top_ff.c) against NumPy's double
    kernel (another formula: the S joints' coordinates) at the same point: theta1 the
    float inputs, theta2 = atan2 of the float cos/sin (not on the unit circle: the
    residual normalizes them). Within TOP_FF_NOISE / 10, where the float kernel is
    1e4 times further off; |theta1| >= 3.1875 rad is declined. And the float kernel's J
    at the normalized point within a third of the certificate's bound of its error."""
    import subprocess

    robot, path, _ = setup
    kin = robot.kin
    rng = np.random.default_rng(8)
    full = kin.top_ik_full(path).value  # theta1, theta2 of the tracking poses
    t1 = np.concatenate([full[:, :3], rng.uniform(-3.1, 3.1, (2000, 3))]).astype(np.float32)
    t2 = np.concatenate([full[:, 3:], rng.uniform(-np.pi, np.pi, (2000, 3))])
    t2 = t2 + rng.normal(0.0, 1e-3, t2.shape)
    drift = 1.0 + rng.normal(0.0, 1e-6, t2.shape)  # step_trig's cos/sin drift off the circle
    c2 = (np.cos(t2) * drift).astype(np.float32)
    s2 = (np.sin(t2) * drift).astype(np.float32)
    t1[:4] = [[3.2, 0.0, 0.0], [-3.1875, 0.0, 0.0], [np.nan, 0.0, 0.0], [-3.18, 0.0, 0.0]]
    src = tmp_path / "residual.c"
    src.write_text(RESIDUAL_MAIN)
    exe = tmp_path / "residual"
    cc = cbuild.find_compiler()
    cmd = [cc, "-std=c99", "-O2", "-DKG_USE_FLOAT", f"-I{FOLDER}", str(src), "-o", str(exe), "-lm"]
    subprocess.run(cmd, check=True, capture_output=True)
    np.concatenate([t1, c2, s2], axis=1).astype(np.float32).tofile(tmp_path / "in.bin")
    subprocess.run([str(exe), str(tmp_path / "in.bin"), str(tmp_path / "out.bin")], check=True)
    out = np.fromfile(tmp_path / "out.bin", dtype=np.float32).reshape(-1, 16).astype(float)
    assert out[:4, 0].tolist() == [0.0, 0.0, 0.0, 1.0]  # beyond the table's range: declined
    ok = out[:, 0] == 1.0
    theta2 = np.arctan2(s2[ok].astype(float), c2[ok].astype(float))
    exact, jac, _ = kin.top_constraints(t1[ok].astype(float), theta2)
    noise = 1e-8 * kin.TOP_RESIDUAL_SCALE  # TOP_FF_NOISE
    # D is returned in float: its last rounding (2^-24 |D|, counted apart) taken off
    err_ff = (np.abs(out[ok, 1:4] - exact) - 2.0**-24 * np.abs(out[ok, 1:4])).max()
    err_float = np.abs(out[ok, 4:7] - exact).max()
    print(f"D error: float-float {err_ff:.2e}, float kernel {err_float:.2e} mm^2")
    assert err_ff <= 0.1 * noise, err_ff
    assert err_float > 1e4 * err_ff  # the float kernel alone would not do
    # The certificate's bound of the float J's error (inf-norm): 3 eps TOP_NOISE.
    err_j = np.abs(out[ok, 7:].reshape(-1, 3, 3) - jac).sum(-1).max()
    bound_j = 3.0 * 2.0**-23 * 16.0 * kin.TOP_RESIDUAL_SCALE
    print(f"J error {err_j:.3g} (bound {bound_j:.3g})")
    assert err_j <= bound_j / 3.0, err_j


# A program around the float fallback's window (plain/top_window.c): rows of theta1,
# previous (float) in; whether the window path answered, its mode count and the modes'
# passive angles (mode 0: the one Newton found from previous) out.
WINDOW_MAIN = r"""
#include <stdio.h>
#include <math.h>
#include "paper_table1_kinematics.c"
int main(int argc, char **argv)
{
    FILE *in = fopen(argv[1], "rb"), *out = fopen(argv[2], "wb");
    float row[6];
    (void)argc;
    while (fread(row, sizeof(float), 6, in) == 6) {
        paper_table1_top_set set;
        float prev6[6], res[2 + 3 * PAPER_TABLE1_TOP_MODES];
        int i, j, ok, doubt = 0;
        for (i = 0; i < 2 + 3 * PAPER_TABLE1_TOP_MODES; ++i) {
            res[i] = NAN;
        }
        paper_table1_top_pose6_principal(row + 3, prev6);
        ok = paper_table1_top_window_candidates(row, row + 3, prev6, &set, &doubt);
        res[0] = (float)ok;
        res[1] = ok ? (float)set.n : 0.0f;
        for (j = 0; ok && j < set.n; ++j) {
            for (i = 0; i < 3; ++i) {
                res[2 + 3 * j + i] = atan2f(set.sin2[j][i], set.cos2[j][i]);
            }
        }
        fwrite(res, sizeof(float), 2 + 3 * PAPER_TABLE1_TOP_MODES, out);
    }
    fclose(in);
    fclose(out);
    return 0;
}
"""


@pytest.mark.skipif(cbuild.find_compiler() is None, reason="no C compiler found")
def test_c_float_window_holds_every_nearer_mode(setup, tmp_path):
    """The float fallback's theta_22 window (plain/top_window.c) against NumPy's global
    mode set: previous one to twenty 1 kHz ticks (0.5 mm, 0.005 rad each) from the
    tracking poses; wherever the window path answers, every NumPy mode nearer previous
    than the window's own first mode is among the window's modes (within 2e-3 rad), but
    where two modes lie within ~0.05 rad in theta_22 (the float scan's limit, as the whole
    circle's: docs/top_fk.md), at most 1e-3 of the rows."""
    import subprocess

    robot, path, th1 = setup
    kin = robot.kin
    rng = np.random.default_rng(12)
    ticks = rng.choice([1.0, 5.0, 20.0], len(path))[:, None]
    prev = path + rng.normal(0.0, 1.0, path.shape) * np.array([0.5, 0.005, 0.005]) * ticks
    a, b = th1.astype(np.float32), prev.astype(np.float32)
    src = tmp_path / "window.c"
    src.write_text(WINDOW_MAIN)
    exe = tmp_path / "window"
    cc = cbuild.find_compiler()
    cmd = [cc, "-std=c99", "-O2", "-DKG_USE_FLOAT", f"-I{FOLDER}", str(src), "-o", str(exe), "-lm"]
    subprocess.run(cmd, check=True, capture_output=True)
    np.concatenate([a, b], axis=1).tofile(tmp_path / "in.bin")
    subprocess.run([str(exe), str(tmp_path / "in.bin"), str(tmp_path / "out.bin")], check=True)
    slots = kin.TOP_POLY_DEGREE + 1
    out = np.fromfile(tmp_path / "out.bin", dtype=np.float32).reshape(-1, 2 + 3 * slots)
    used = out[:, 0] == 1.0
    print(f"window path on {used.mean():.1%} of {len(used)} rows")
    assert used.mean() > 0.9  # one to twenty ticks: the window is narrow
    m = kin.top_fk_modes(a[used].astype(float))
    p6 = top_pose6_principal(kin, b[used].astype(float))
    c_modes = out[used, 2:].reshape(-1, slots, 3).astype(float)
    missed = 0
    for r in range(len(p6)):
        valid = m.valid[r]
        dist = kin.top_distance(m.pose6[r][valid], p6[r])
        th2 = m.theta2[r][valid]
        mine = c_modes[r][: int(out[used][r, 1])]
        # x: the NumPy mode the window's first one is
        gap0 = np.abs(np.angle(np.exp(1j * (th2 - mine[0])))).max(-1)
        assert gap0.min() < 2e-3, r  # the first mode is a true mode
        for t in th2[dist < dist[np.argmin(gap0)] - 1e-9]:
            gap = np.abs(np.angle(np.exp(1j * (mine - t)))).max(-1)
            missed += int(gap.min() > 2e-3)
    print(f"nearer modes missed on {missed} of {len(p6)} rows")
    assert missed <= 1e-3 * len(p6), missed
