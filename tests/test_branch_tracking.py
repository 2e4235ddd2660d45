"""FK from the previous state never jumps to another assembly mode (issue 5, part 4).

Compared against: the commanded poses (to 1e-9 at every 1 kHz sample); the working-
mode FK without a previous state; every other real assembly mode of the bottom
(fk_all), which must stay far away; and, at the singular point, a finite-difference
Jacobian of the loop closures built here from the geometry numbers alone.
"""

import math

import numpy as np
import pytest

from kinegen import simulate as sim
from kinegen import trajectories as tr
from kinegen.encoders import EncoderModel


@pytest.fixture(scope="module")
def runs(robot):
    return [sim.run_trajectory(robot, t) for t in tr.paper_experiments(robot, rate=1000.0)]


def test_every_sample_recovers_the_commanded_pose(runs):
    for run in runs:
        assert (run["status"] == 0).all()
        np.testing.assert_allclose(run["recovered"], run["traj"].pose, atol=1e-9, rtol=0)


def test_every_recovered_pose_is_in_the_working_mode(robot, runs):
    kin = robot.kin
    for run in runs:
        rec, q = run["recovered"], run["q"]
        assert kin.bottom_working_mode(q[:, :3], rec[:, :3]).all()
        theta = kin.top_ik_full(rec[:, 3:])
        assert (theta.status == 0).all()
        pose6 = kin.top_fk6(q[:, 3:], rec[:, 3:]).value
        assert kin.top_working_mode(theta.value[:, :3], theta.value[:, 3:], pose6).all()
        # and the FK that knows nothing of the past agrees everywhere
        assert (run["plain"].status == 0).all()
        np.testing.assert_allclose(run["plain"].value, rec, atol=1e-9, rtol=0)


def test_other_bottom_assembly_modes_stay_far(robot, runs):
    """No other real mode comes near: a jump would be a visible, large error."""
    for run in runs:
        q = run["q"][::10, :3]
        cands, valid, _ = robot.bottom.fk_all(q)
        rec = run["recovered"][::10, None, :3]
        dist = np.sqrt(robot.kin.bottom_distance(np.where(valid[..., None], cands, 0.0), rec))
        dist = np.where(valid, dist, np.inf)
        nearest_other = np.sort(dist, axis=-1)[:, 1]  # [:, 0] is the tracked mode itself
        assert (np.sort(dist, axis=-1)[:, 0] < 1e-8).all()
        assert nearest_other.min() > 20.0  # mm in ROBOT.md's metric


def test_encoder_noise_does_not_cause_a_jump(robot):
    traj = tr.bottom_experiment(robot)
    run = sim.run_trajectory(robot, traj, EncoderModel(noise_counts=3.0, seed=11))
    assert (run["status"] == 0).all()
    # linear bound from the actual reading errors: a jump to another mode would break it
    j_pose = robot.jacobian(run["q"], traj.pose)[0]
    bound = np.einsum("kij,kj->ki", np.abs(j_pose), np.abs(run["q_read"] - run["q"]))
    bound[:, sim.ANGLES] = np.degrees(bound[:, sim.ANGLES])
    assert (run["err"] <= 1.01 * bound + 1e-9).all()
    assert run["err"].max() > 1e-4  # the noise is really there


def _loop_closure_jacobian(robot, pose3, d, h=1e-6):
    """d F / d pose by central differences, F_i = |p + R b_i - a_i - d_i u|^2 - rho_i^2."""
    g = robot.geometry.numeric_values()
    a = np.array([[g[f"a{i}_x"], g[f"a{i}_y"]] for i in (1, 2, 3)])
    b = np.array([[g[f"b{i}_x"], g[f"b{i}_y"]] for i in (1, 2, 3)])
    u = np.array([[g[f"u{i}_x"], g[f"u{i}_y"]] for i in (1, 2, 3)])
    rho = np.array([g[f"rho_{i}"] for i in (1, 2, 3)])

    def f(p):
        c, s = math.cos(p[2]), math.sin(p[2])
        joint = p[:2] + b @ np.array([[c, s], [-s, c]])
        return ((joint - a - d[:, None] * u) ** 2).sum(-1) - rho**2  # u: (3, 2), per slider

    cols = [(f(pose3 + h * e) - f(pose3 - h * e)) / (2 * h) for e in np.eye(3)]
    return np.stack(cols, -1)


def test_singular_point_is_a_type_two_singularity(robot):
    x_star = sim.bottom_singular_x(robot)
    pose = np.array([x_star, 0.0, sim.SINGULAR_PHI])
    d = sim.raw_sliders(robot, pose)
    s = np.linalg.svd(_loop_closure_jacobian(robot, pose, d), compute_uv=False)
    far = np.array([0.0, 0.0, sim.SINGULAR_PHI])
    s_far = np.linalg.svd(
        _loop_closure_jacobian(robot, far, sim.raw_sliders(robot, far)), compute_uv=False
    )
    assert s[-1] / s[0] < 1e-7 < s_far[-1] / s_far[0]


def test_approaching_the_singularity_is_reported(any_robot):
    sing = sim.singular_experiment(any_robot, EncoderModel())
    det, cond, d = np.abs(sing["det_ratio"]), sing["cond"], sing["distance"]
    assert d[-1] == pytest.approx(0.01, abs=1e-9)
    assert det[-1] < 1e-4 < 0.1 < det[0] and cond[-1] > 1e4 > 10 > cond[0]
    assert (sing["exact"]["status"] == 0).all()
    assert sing["exact"]["err"].max() < 1e-8  # exact IK/FK still holds on the approach
    enc_err = sing["noisy"]["err"][:, :2].max(-1)
    far = d > 0.6 * d[0]
    assert np.nanmax(enc_err[d < 0.1]) > 20 * enc_err[far].max()  # the encoders' error grows
    # near the fold some quantized readings have no real assembly: reported, only there
    failed = sing["noisy"]["status"] != 0
    assert (sing["noisy"]["status"][failed] == 2).all()  # UNREACHABLE
    assert (d[failed] < 2.0).all() and (sing["noisy"]["status"][d > 2.0] == 0).all()
    summary = sim._singular_summary(sing)
    assert summary["encoder_failed_steps"] == failed.sum()


def test_commanding_past_the_singularity_does_not_cross_it(any_robot):
    c = sim.crossing_experiment(any_robot)
    assert c["past"] > 0 and c["ik_wrong_mode_past"] == c["past"]  # IK refuses those poses
    assert c["max_err_before"] < 1e-8
    # the FK from the previous state stays in the working mode (the physical branch)
    assert c["tracked_equals_working_mode_past"] == c["past"]
    assert c["max_err_past"] > 0.1
