"""The home figures of ROBOT.md (hand-typed from it, not from the code)."""

import numpy as np


def test_home_actuators_match_robot_md(robot):
    q = robot.ik(robot.home)
    assert np.allclose(q[:3], [-224.4994, 167.0329, -167.0329], atol=1e-4)
    assert np.allclose(np.degrees(q[3:]), -37.6416, atol=1e-4)


def test_home_passive_angles_match_robot_md(robot):
    full = robot.kin.top_ik_full(robot.home[3:]).value
    assert np.allclose(np.degrees(full[3:]), -140.2619, atol=1e-4)


def test_home_fk_is_home(robot):
    home = robot.home
    assert np.allclose(home, [0, 0, 0, 250, 0, 0])
    assert np.abs(robot.fk(robot.ik(home)) - home).max() < 1e-12


def test_home_bottom_has_two_modes_between_the_rails(robot):
    """The default's quartic: the real modes at home, one of them the working mode."""
    d = robot.ik(robot.home)[:3]
    modes, valid, _ = robot.bottom.fk_all(d)
    assert valid.sum() >= 2
    wm = robot.kin.bottom_working_mode(np.broadcast_to(d, modes.shape), np.nan_to_num(modes))
    assert (wm & valid).sum() == 1


def test_home_needle_tip_and_transform(robot):
    T = robot.transform(robot.home)
    assert np.allclose(T, [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 250], [0, 0, 0, 1]])
    assert np.allclose(robot.needle_tip(robot.home), [0, 0, 370])
