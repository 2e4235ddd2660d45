"""The paper's simulation experiments (kinegen.simulate, kinegen.trajectories).

Compared against: hand-computed quintic values; the commanded trajectory (the IK/FK
errors must beat the paper's figures by orders of magnitude); the literal
step-by-step FK loop (the batched fixed-point tracker must reproduce it); T_sc (the
insertion must run along the needle's own axis).
"""

import argparse

import numpy as np
import pytest
from pictures import coloured_fraction

from kinegen import simulate as sim
from kinegen import trajectories as tr
from kinegen.encoders import EncoderModel


def test_quintic_matches_hand_values():
    # s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5; s(1/4) = 0.15625 - 0.05859375 + 0.005859375
    s = tr.quintic(np.array([0.0, 0.25, 0.5, 1.0]))
    np.testing.assert_allclose(s, [0.0, 0.103515625, 0.5, 1.0], atol=1e-15)
    h = 1e-4  # velocity and acceleration vanish at both ends (central differences)
    for end in (0.0, 1.0):
        tau = np.clip(end + np.array([-h, 0.0, h]), 0.0, 1.0)
        assert abs(np.diff(tr.quintic(tau)).max()) < 1e-10


def test_segment_samples_and_endpoints(robot):
    goal = robot.home + np.array([10.0, -5.0, 0.1, 0.0, 0.0, 0.0])
    t, pose = tr.segment(robot.home, goal, 2.0, rate=1000.0)
    assert len(t) == 2001 and t[-1] == 2.0
    np.testing.assert_array_equal(pose[0], robot.home)
    np.testing.assert_allclose(pose[-1], goal, atol=1e-12)
    with pytest.raises(ValueError, match="duration"):
        tr.segment(robot.home, goal, 0.0)


def test_insertion_runs_along_the_needle_axis(robot):
    aim = robot.home.copy()
    aim[:3] = tr.BOTTOM_TARGET
    aim[3:] = tr.TOP_TARGET
    goal = tr.insertion_goal(robot, aim, 40.0)
    t_aim, t_goal = robot.transform(aim), robot.transform(goal)
    np.testing.assert_allclose(t_goal[:3, :3], t_aim[:3, :3], atol=1e-12)  # same orientation
    step = robot.needle_tip(goal) - robot.needle_tip(aim)
    np.testing.assert_allclose(step, 40.0 * t_aim[:3, 2], atol=1e-9)  # along z_c, 40 mm


def test_designed_trajectories_are_reachable(robot):
    for traj in tr.paper_experiments(robot):
        r = robot.ik(traj.pose, check=False)
        assert (r.status == 0).all(), traj.name
        assert np.all(np.diff(traj.t) > 0)


@pytest.fixture(scope="module")
def runs(robot):
    return {t.name: sim.run_trajectory(robot, t) for t in tr.paper_experiments(robot)}


def test_exact_ik_fk_beats_the_paper(runs):
    # paper: 0.322 mm, 0.187 mm, 0.393 deg (bottom); 0.0024 mm, 0.008, 0.0046 deg (top)
    for name, cols in (("bottom", (0, 1, 2)), ("top", (3, 4, 5))):
        run = runs[name]
        assert (run["status"] == 0).all()
        err = run["err"][:, cols]
        assert err.mean(0).max() < 1e-9, name
        for c in cols:
            assert err[:, cols.index(c)].mean() < 1e-6 * sim.PAPER[sim.POSE_NAMES[c]]
        assert run["tip"].max() < 1e-9


def test_fixed_point_tracker_equals_the_step_by_step_loop(robot):
    enc = EncoderModel(noise_counts=0.7, seed=3)
    for traj in tr.paper_experiments(robot):
        piece = slice(len(traj) // 2, len(traj) // 2 + 150)
        q = robot.ik(traj.pose[piece])
        for qq in (q, enc.read(q)):
            start = traj.pose[piece][0]
            fast, status, info = sim.track(robot, qq, start)
            slow, slow_status = sim.track_sequential(robot, qq, start)
            assert info["method"] == "fixed point"
            np.testing.assert_array_equal(status, slow_status)
            np.testing.assert_allclose(fast, slow, atol=1e-10, rtol=0)


def test_tracker_keeps_the_last_good_pose_after_a_failed_step(robot):
    q = robot.ik(np.tile(robot.home, (5, 1)))
    q[2, 0] = 1e4  # slider 1 far beyond its stroke: that step fails
    fast, status, _ = sim.track(robot, q, robot.home)
    slow, slow_status = sim.track_sequential(robot, q, robot.home)
    assert status[2] != 0 and (np.delete(status, 2) == 0).all()
    np.testing.assert_array_equal(status, slow_status)
    np.testing.assert_allclose(np.delete(fast, 2, 0), np.delete(slow, 2, 0), atol=1e-12)


def test_report_writes_table_and_pictures(robot, tmp_path):
    s = sim.report(robot, tmp_path, singular=False)
    names = [row[0] for row in s["table"]]
    assert names[:6] == ["p_x", "p_y", "phi", "q_z", "psi_x", "psi_y"]
    for name, _unit, paper, mean, _mx, enc_mean, _emx in s["table"][:6]:
        assert mean < 1e-9 < enc_mean < paper * 5, name  # exact << encoders ~ paper's order
    for png in s["images"]:
        path = tmp_path / png.split("/")[-1]
        # data in colour (robot links, error curves), not an empty set of axes
        frac = coloured_fraction(path)
        assert 0.005 < frac < 0.6, (path, frac)
    assert (tmp_path / "summary.json").is_file() and (tmp_path / "errors.md").is_file()
    assert s["failed"] is False and "| p_x | mm | 0.322 |" in s["text"]  # what build prints


def _args(argv):
    p = argparse.ArgumentParser()
    p.add_argument("--geometry")
    sim.add_arguments(p)
    return p.parse_args(argv)


def test_cli_rejects_bad_options(tmp_path):
    with pytest.raises(ValueError, match="--rate"):
        sim.run(_args(["--rate", "-5", "--out", str(tmp_path)]))
    with pytest.raises(ValueError, match="linear encoder resolution"):
        sim.run(_args(["--linear-um", "0", "--out", str(tmp_path)]))


def test_unreachable_trajectory_names_the_limit(robot):
    far = robot.home.copy()
    far[0] = 150.0  # bottom joint 2 out of reach of rail 2
    traj = tr.Trajectory("far", np.array([0.0, 1.0]), np.vstack([robot.home, far]))
    with pytest.raises(ValueError, match=r"row 1.*leg 2"):
        sim.run_trajectory(robot, traj)
