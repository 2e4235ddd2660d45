"""kinegen calibrate and kinegen tolerance (docs/calibration.md).

The synthetic robot's measurements come from the independent model in reference.py
(tests/calib_synth.py), never from the calibration model under test.
"""

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinegen.calibration import (
    CalibrationError,
    Model,
    parameter_table,
    read_measurements,
    run_calibration,
    suggest_poses,
    write_measurements,
)
from kinegen.calibration.fit import calibrate, pose_jacobians
from kinegen.cli import EXIT_OUTPUT, EXIT_USAGE, main
from kinegen.geometry import load_geometry
from kinegen.reference import sample_poses
from kinegen.tolerance import ToleranceError, read_tolerances, study

sys.path.insert(0, str(Path(__file__).parent))
import calib_synth as cs  # noqa: E402

NOISE = 0.02
BOX = (np.array([-90.0, -90.0, -0.3, 200.0, -0.3, -0.3]), np.array([90, 90, 0.3, 320, 0.3, 0.3]))


@pytest.fixture(scope="module")
def model(robot):
    return Model(robot.geometry)


# Poses of the round trips: 100 fitted and 25 held out (hold-out fraction 0.2). With the
# six leg angles fitted too (38 identifiable parameters, 41 in the tracker frame), 56
# fitted poses left 0.023 mm (0.030 mm in the tracker frame) on the held-out poses against
# the truth; 100 bring it below the noise (0.012 / 0.011 mm here; seeds 1-13:
# 0.012-0.019 mm but for seed 8's one held-out pose beyond the fitted ones, 0.028 mm:
# docs/calibration.md, "Measured figures").
N_POSES = 125


@pytest.fixture(scope="module")
def synthetic(robot):
    """A perturbed robot (0.2 mm / 0.2 deg per parameter) and N_POSES poses it assembles in."""
    rng = np.random.default_rng(7)
    g_true, zeros, thz = cs.perturb(robot.geometry, rng)
    q = robot.ik(sample_poses(robot, N_POSES + 10, rng, box=BOX))
    tips, axes, ok = cs.measure(robot, g_true, zeros, thz, q)
    return {
        "g": g_true,
        "zeros": zeros,
        "thz": thz,
        "q": q[ok][:N_POSES],
        "tips": tips[:N_POSES],
        "axes": axes[:N_POSES],
        "rng": rng,
    }


def _true_error(robot, cal_file, data, q, tips_true, to_frame=None):
    """Tip error (N,) of the calibrated file (plus reported offsets) against the truth,
    both through the independent model; to_frame maps {s} tips into the tracker frame."""
    g_cal = load_geometry(cal_file)  # it carries the encoder zeros (active_angle_zero_deg)
    pred, _, ok = cs.measure(robot, g_cal, np.zeros(3), np.zeros(3), q)
    assert ok.all()
    if to_frame is not None:
        pred = to_frame(pred)
    return np.linalg.norm(pred - tips_true, axis=1)


def test_identification_jacobian_against_independent_finite_differences(robot):
    """d tip / d parameter of the SymPy model vs central differences of reference.py,
    for every parameter of the table (the leg angles alpha_1, beta_1 included)."""
    model = Model(robot.geometry, parameter_table())
    rng = np.random.default_rng(3)
    q = robot.ik(sample_poses(robot, 4, rng, box=BOX))
    x = model.start(robot, q)
    jac = model.jacobian(x, q, np.zeros(model.n))[:, :3]
    g = robot.geometry
    h = 1e-4

    def shifted(name, s):
        b, t = g.bottom, g.top
        z, o = np.zeros(3), np.zeros(3)
        if name.startswith("rail_angle_"):
            dirs = list(b.directions)
            k = int(name[-1]) - 1
            gam = math.atan2(dirs[k][1], dirs[k][0]) + s
            dirs[k] = (math.cos(gam), math.sin(gam))
            return (
                dataclasses.replace(g, bottom=dataclasses.replace(b, rail_directions=tuple(dirs))),
                z,
                o,
            )
        if name[0] in "ab" and name[1].isdigit():
            key = "slider_reference" if name[0] == "a" else "platform_joints"
            pts = [list(p) for p in getattr(b, key)]
            pts[int(name[1]) - 1]["xy".index(name[3])] += s
            return (
                dataclasses.replace(
                    g, bottom=dataclasses.replace(b, **{key: tuple(map(tuple, pts))})
                ),
                z,
                o,
            )
        if name.startswith("rho_"):
            rho = list(b.rod_lengths)
            rho[int(name[-1]) - 1] += s
            return (
                dataclasses.replace(g, bottom=dataclasses.replace(b, rod_lengths=tuple(rho))),
                z,
                o,
            )
        if name.startswith("slider_zero_"):
            z[int(name[-1]) - 1] = s
            return g, z, o
        if name.startswith("theta_zero_"):
            o[int(name[-1]) - 1] = s
            return g, z, o
        if name == "needle_length":
            return dataclasses.replace(g, needle_length=g.needle_length + s), z, o
        if name.startswith(("base_angle_", "platform_angle_")):
            key = name[:-2] + "_deg"
            legs = list(getattr(t, key))
            legs[int(name[-1]) - 1] += math.degrees(s)
            return dataclasses.replace(g, top=dataclasses.replace(t, **{key: tuple(legs)})), z, o
        key = {
            "r_b": "base_radius",
            "r_c": "platform_radius",
            "l_1": "lower_link",
            "l_2": "upper_link",
        }[name[:3]]
        leg = int(name[-1]) - 1  # one leg's value (the file holds one per leg)
        legs = list(getattr(t, key))
        legs[leg] += s
        return (
            dataclasses.replace(g, top=dataclasses.replace(t, **{key: tuple(legs)})),
            z,
            o,
        )

    assert {"base_angle_1", "platform_angle_3"} <= set(model.names)
    for j, name in enumerate(model.names):
        tp = cs.measure(robot, *shifted(name, h), q)[0]
        tm = cs.measure(robot, *shifted(name, -h), q)[0]
        fd = (tp - tm) / (2 * h)
        scale = max(np.abs(fd).max(), 1.0)
        assert np.abs(jac[:, :, j] - fd).max() < 1e-5 * scale, name


def test_round_trip_calibrated_file_reaches_noise_level(robot, synthetic, tmp_path):
    """Perturbed robot + 0.02 mm noise -> calibrate nominal -> calibrated file (loaded,
    regenerated for the final check) predicts the truth on held-out poses to noise level."""
    s = synthetic
    rng = np.random.default_rng(11)
    noisy = s["tips"] + rng.normal(0, NOISE, s["tips"].shape)
    write_measurements(tmp_path / "m.csv", s["q"], noisy)
    out = tmp_path / "cal.toml"
    data = run_calibration(
        robot.geometry,
        tmp_path / "m.csv",
        out,
        report=tmp_path / "rep",
        holdout=0.2,
        robot=robot,
        check=True,
        regen_root=tmp_path / "gen",
    )
    assert data["regenerated_check_mm"] < 1e-6
    cal = data["calibration"]
    hold = cal.holdout_rows
    before = np.linalg.norm(cal.per_pose_before[hold])
    err = _true_error(robot, out, data, s["q"][hold], s["tips"][hold])
    rms = float(np.sqrt(np.mean(err**2)))
    assert before / math.sqrt(hold.size) > 1.0  # the perturbation matters: > 1 mm RMS
    # The bound: the 3D tip error against the (noise-free) truth below the per-axis noise
    # sigma, so below what one tracker reading resolves (its 3D noise is sqrt(3) sigma):
    # what is left is the estimate's own noise (about sigma sqrt(3 k / M) for k = 38
    # parameters from M = 300 residuals, 0.012 mm; 0.0118 mm measured here), no
    # model error. (With the leg angles held at nominal the other parameters absorb most
    # of their 0.2 deg: 0.018-0.029 mm, so the angles are checked against the truth below.)
    assert rms < NOISE, rms
    g_cal = load_geometry(out)
    assert g_cal.name == "paper_table1_calibrated"
    names = cal.problem.names

    def stds(fmt, legs=(1, 2, 3)):
        return np.array([cal.std[names.index(fmt.format(i))] for i in legs])

    # the encoder zeros of the active joints are identified (true values known)
    # (each within 4 of its reported standard uncertainties: with a radius and two links
    # per leg free, the zeros are known to ~0.02 deg from these 100 poses, not better)
    err = np.abs(np.radians(data["theta_zero_offsets_deg"]) - s["thz"])
    std = stds("theta_zero_{}")
    assert (err < 4 * std).all() and (std < math.radians(0.03)).all(), (err, std)
    # the leg angles: alpha_1, beta_1 held by design, so what is identified is each
    # angle from leg 1's (the gauge-free part), against the truth's
    for key, fmt in (
        ("base_angle_deg", "base_angle_{}"),
        ("platform_angle_deg", "platform_angle_{}"),
    ):
        got, true = np.radians(getattr(g_cal.top, key)), np.radians(getattr(s["g"].top, key))
        err = np.abs((got[1:] - got[0]) - (true[1:] - true[0]))
        assert (err < 4 * stds(fmt, (2, 3))).all(), (key, err)
        assert got[0] == pytest.approx(math.radians(getattr(robot.geometry.top, key)[0]), abs=1e-12)
    # the slider zeros cannot be told from a_i along the rail: reported as held
    assert any("slider_zero_1" in t for t in (h["text"] for h in cal.held))
    for f in ("report.txt", "report.json", "residuals.png"):
        assert (tmp_path / "rep" / f).stat().st_size > 0


def test_round_trip_in_a_rotated_shifted_tracker_frame(robot, synthetic, tmp_path):
    """Measurements in a tracker frame: the transform is identified with the geometry."""
    s = synthetic
    rot = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()  # tracker -> {s}
    shift = np.array([100.0, -50.0, 30.0])

    def to_tracker(tip_s):
        return (tip_s - shift) @ rot

    rng = np.random.default_rng(12)
    meas = to_tracker(s["tips"]) + rng.normal(0, NOISE, s["tips"].shape)
    write_measurements(tmp_path / "m.csv", s["q"], meas)
    out = tmp_path / "cal.toml"
    data = run_calibration(
        robot.geometry,
        tmp_path / "m.csv",
        out,
        tracker=True,
        holdout=0.2,
        robot=robot,
        check=False,
    )
    cal = data["calibration"]
    hold = cal.holdout_rows
    r_id = np.array(data["tracker_to_s"]["rotation"])
    t_id = np.array(data["tracker_to_s"]["translation_mm"])
    err = _true_error(
        robot,
        out,
        data,
        s["q"][hold],
        to_tracker(s["tips"][hold]),
        to_frame=lambda tip: (tip - t_id) @ r_id,
    )
    assert float(np.sqrt(np.mean(err**2))) < NOISE
    # the identified transform is the true one up to the gauge, a rigid motion of {s}
    # within z_s = 0: r_id = R_z(delta) rot and t_id = R_z(delta) shift + (dx, dy, 0)
    gauge = r_id @ rot.T
    assert abs(gauge[2, 2] - 1.0) < 1e-6 and np.abs(gauge[2, :2]).max() < 1e-3
    assert np.abs(gauge[:2, 2]).max() < 1e-3 and abs(math.atan2(gauge[1, 0], gauge[0, 0])) < 0.05
    # z_s: the poorest-conditioned direction left (lengths along the legs trade with it)
    assert abs((t_id - gauge @ shift)[2]) < 2.0  # mm
    # the gauge: a rigid motion of {s} within z_s = 0 cannot be told from the tracker's:
    # 3 slider zeros + the turn about z_s + the shifts along and across the rails, all
    # held (the turn used to be fitted: at the measured tips its column showed through
    # the residual, skew(z_s) r, and it came out 5)
    assert cal.start["parameters"] - cal.start["rank"] == 6
    held = [h["terms"] for h in cal.held]
    assert any("tracker_rz" in t and "rail_angle_1" in t for t in held), held


def test_unseen_parameters_are_reported_and_held(robot, synthetic, tmp_path):
    """A designed case: the top never moves, so the top's own parameters only shift one
    fixed point of {b}; they are reported and held at nominal, not fitted to noise."""
    s = synthetic
    rng = np.random.default_rng(13)
    poses = sample_poses(robot, 40, rng, box=BOX)
    poses[:, 3:] = robot.home[3:]
    q = robot.ik(poses)
    tips, _, ok = cs.measure(robot, s["g"], s["zeros"], s["thz"], q, rng, NOISE)
    write_measurements(tmp_path / "m.csv", q[ok], tips)
    data = run_calibration(
        robot.geometry,
        tmp_path / "m.csv",
        tmp_path / "c.toml",
        holdout=0.0,
        robot=robot,
        check=False,
    )
    cal = data["calibration"]
    held = " ".join(h["text"] for h in cal.held)
    for name in ("r_c", "l_1", "l_2", "theta_zero_1", "theta_zero_2", "theta_zero_3"):
        assert name in held, name
    assert len(cal.held) >= 8  # 3 slider zeros + at least 5 top combinations
    # held directions are exactly at nominal, and the fit still reaches the noise
    z = cal.theta / cal.problem.scales
    assert np.abs(cal.start["null_basis"].T @ z).max() < 1e-9
    assert cal.errors["fit_after"]["rms_mm"] < 2 * NOISE * math.sqrt(3)
    # what is fitted is determined by the data: every fitted parameter's standard
    # uncertainty is below one scaled unit (1 mm, 0.57 deg), none a noise-driven blow-up
    assert (cal.std / cal.problem.scales).max() < 1.0
    # the zeros are written per leg in the file's key as fitted: held are directions
    # (combinations), so a zero may still move along the fixed point's three visible ones
    written = load_geometry(tmp_path / "c.toml").top.active_angle_zero_deg
    fitted = np.add(robot.geometry.top.active_angle_zero_deg, data["theta_zero_offsets_deg"])
    assert np.allclose(written, fitted, rtol=0, atol=1e-9)


def test_leg_angle_gauges_are_invisible_and_held_by_design(robot, model):
    """With every leg angle free, two directions move no tool point: a turn of {b} about
    z_b (each alpha_i and each b_i turned by the same angle) and a turn of {c} about the
    needle (each beta_i). Checked on 25 poses against the turns written out here, and
    the calibration's table (alpha_1, beta_1 fixed) has only the slider zeros left."""
    full = Model(robot.geometry, parameter_table())
    q = robot.ik(sample_poses(robot, 25, np.random.default_rng(9), box=BOX))
    j = pose_jacobians(full, robot, q, with_axis=True)[0].reshape(-1, full.n) / full.scales
    col = {n: k for k, n in enumerate(full.names)}
    turn_b, turn_c = np.zeros(full.n), np.zeros(full.n)
    for i, (bx, by) in enumerate(robot.geometry.bottom.platform_joints, start=1):
        turn_b[col[f"base_angle_{i}"]] = 1.0  # rad
        turn_b[col[f"b{i}_x"]], turn_b[col[f"b{i}_y"]] = -by, bx  # d(R(t) b_i)/dt, mm
        turn_c[col[f"platform_angle_{i}"]] = 1.0
    for v in (turn_b, turn_c):
        assert np.abs(j @ v).max() < 1e-9 * np.abs(j).max() * np.abs(v).max()
    s = np.linalg.svd(j * full.scales, compute_uv=False)
    assert int(np.sum(s > 1e-6 * s[0])) == full.n - 5  # 3 slider zeros + the 2 turns
    blocks = pose_jacobians(model, robot, q, with_axis=True)[0].reshape(-1, model.n)
    s = np.linalg.svd(blocks, compute_uv=False)
    assert model.n == full.n - 2 and int(np.sum(s > 1e-6 * s[0])) == model.n - 3


def test_suggested_poses_are_inside_limits_and_beat_random(robot, model, synthetic, tmp_path):
    rng = np.random.default_rng(5)
    poses, q, rep = suggest_poses(model, robot, 16, rng, candidates=400)
    r = robot.ik(poses, check=False)
    assert (r.status == 0).all()  # every limit holds (the generated IK checks them all)
    assert np.allclose(r.value, q)
    assert rep["suggested"]["O1"] > rep["random"]["O1"]
    # the perturbed robot (0.2 mm / 0.2 deg) reaches every suggested pose: candidates
    # near the FK's folds are left out (without that, 2 of these 16 it cannot reach)
    s = synthetic
    assert cs.measure(robot, s["g"], s["zeros"], s["thz"], q)[2].all()
    assert rep["left_out_near_folds"] > 0
    assert rep["suggested"]["rank"] == rep["structurally_identifiable"] == model.n - 3
    # the design's O1 is that of the returned poses (recomputed independently of it)
    blocks, _ = pose_jacobians(model, robot, q)
    s = np.linalg.svd(blocks.reshape(-1, model.n), compute_uv=False)[: model.n - 3]
    o1 = np.exp(np.mean(np.log(s))) / math.sqrt(3 * len(q))
    assert o1 == pytest.approx(rep["suggested"]["O1"], rel=1e-9)
    write_measurements(tmp_path / "p.csv", q, None, None, poses)
    with pytest.raises(CalibrationError, match="missing column"):
        read_measurements(tmp_path / "p.csv")  # a plan has no measured tips yet


def test_tolerance_linearised_against_monte_carlo(robot, tmp_path):
    """The linear figure (Jacobian) against the exact kinematics on the same draws."""
    f = tmp_path / "t.toml"
    f.write_text('distribution = "uniform"\nlength_mm = 0.05\nangle_deg = 0.05\n')
    model = Model(robot.geometry, parameter_table())  # every leg angle has a tolerance
    tol, dist = read_tolerances(f, model.parameters)
    res = study(robot, tol, dist, n_poses=150, n_linear=400, n_mc=40, seed=2, model=model)
    mc = res["monte_carlo"]
    assert mc["p95_mm"] == pytest.approx(mc["linear_paired_p95_mm"], rel=0.05)
    assert mc["p50_mm"] == pytest.approx(res["linear"]["p50_mm"], rel=0.1)
    assert abs(sum(d["share"] for d in res["dominant"]) - 1) < 1e-12


def test_bad_inputs_name_the_problem(tmp_path, capsys):
    m = tmp_path / "m.csv"
    m.write_text("d_1,d_2,d_3,theta_11,theta_21,theta_31,x,y,z\n1,2,3,0,0,0,1,2,oops\n")
    out = ["--out", str(tmp_path / "c.toml")]
    assert main(["calibrate", "--measurements", str(m), *out]) == EXIT_USAGE
    assert "row 1, column z: not a number" in capsys.readouterr().err
    assert main(["calibrate", "--measurements", str(tmp_path / "none.csv"), *out]) == EXIT_OUTPUT
    assert "none.csv: measurement file not found" in capsys.readouterr().err
    assert not (tmp_path / "c.toml").exists()
    m.write_text("d_1,d_2,d_3,theta_11,theta_21,theta_31,x,y,z,ax,ay,az\n1,2,3,0,0,0,1,2,3,0,0,2\n")
    with pytest.raises(CalibrationError, match="row 1: the axis"):
        read_measurements(m)
    t = tmp_path / "t.toml"
    t.write_text("length_mm = 0.05\nangle_deg = 0.05\n[parameters]\nrho_9 = 1\n")
    with pytest.raises(ToleranceError, match="parameters.rho_9: unknown parameter"):
        read_tolerances(t)
    t.write_text("length_mm = -1\nangle_deg = 0.05\n")
    with pytest.raises(ToleranceError, match="length_mm: must be >= 0"):
        read_tolerances(t)


def test_a_pose_past_a_fold_is_left_out_not_fitted(robot, model):
    """30 whole-workspace poses of which one (row 11) lies near a fold of the FK: the
    perturbed robot's assembly there is not the one the candidate geometries reach from
    the nominal, so every trial step toward the truth failed and the fit stalled at
    0.20 mm RMS (0.74 mm max; with fit.MAX_REFITS = 0 it still does). Now the row is named
    as left out and the rest reach the noise level, checked against the truth."""
    rng = np.random.default_rng(7)
    g_true, zeros, thz = cs.perturb(robot.geometry, rng)
    q = robot.ik(sample_poses(robot, 40, rng))
    tips, _, ok = cs.measure(robot, g_true, zeros, thz, q)
    q, tips_true = q[ok][:30], tips[:30]
    noisy = tips_true + rng.normal(0, NOISE, tips_true.shape)
    cal = calibrate(model, robot, q, noisy)
    assert 1 <= cal.dropped_rows.size <= 2, cal.dropped_rows
    assert np.isnan(cal.per_pose_after[cal.dropped_rows]).all()
    assert cal.errors["fit_after"]["rms_mm"] < 2.5 * NOISE, cal.errors
    # the identified geometry against the truth, through the independent model
    kept = np.setdiff1d(np.arange(len(q)), cal.dropped_rows)
    p = cal.theta[: model.n]
    x = model.fk(model.start(robot, q[kept]), q[kept], p)
    pred = model.tool(x, q[kept], p)[:, :3]
    # at the estimate's noise: 38 parameters from 28 x 3 residuals leave about
    # sigma sqrt(k / N) = 0.023 mm on the fitted poses (0.020 here), not the stall's 0.20
    assert np.sqrt(np.mean(np.sum((pred - tips_true[kept]) ** 2, 1))) < 1.5 * NOISE
