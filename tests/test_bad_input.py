"""Bad inputs get a status or an error that names the leg and the limit, never a NaN."""

import numpy as np
import pytest

from kinegen.cli import main
from kinegen.robot import KinematicsError
from kinegen.status import CODE, LIMIT


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nan_and_inf_poses_are_bad_input(robot, bad):
    for k in range(6):
        pose = robot.home.copy()
        pose[k] = bad
        r = robot.ik(pose, check=False)
        assert r.status == CODE["BAD_INPUT"] and np.isnan(r.value).all()
        q = robot.ik(robot.home)
        q[k] = bad
        assert robot.fk(q, check=False).status == CODE["BAD_INPUT"]


def test_batch_rows_fail_alone(robot):
    pose = np.tile(robot.home, (4, 1))
    pose[1, 0] = np.nan
    pose[2, 0] = 500.0  # p_x far beyond the rods' reach
    r = robot.ik(pose, check=False)
    assert list(r.status) == [0, CODE["BAD_INPUT"], CODE["UNREACHABLE"], 0]
    assert np.isfinite(r.value[[0, 3]]).all() and np.isnan(r.value[[1, 2]]).all()
    with pytest.raises(KinematicsError, match=r"row 1"):
        robot.ik(pose)


def test_unreachable_bottom_pose_names_the_leg(robot):
    pose = robot.home.copy()
    pose[0] = 300.0  # B_2 = (250, 0) is 410 mm from rail 2, its rod is 200 mm
    r = robot.ik(pose, check=False)
    assert r.status == CODE["UNREACHABLE"] and r.leg == 2 and r.limit == LIMIT["RAIL_REACH"]
    with pytest.raises(KinematicsError, match="leg 2: rod cannot reach its rail"):
        robot.ik(pose)


def test_stroke_limit_names_the_slider(robot):
    pose = robot.home.copy()
    pose[1] = 300.0  # d = (76, 467, 133): slider 2 passes its +400 mm end
    r = robot.ik(pose, check=False)
    assert r.status == CODE["JOINT_LIMIT"] and r.leg == 2 and r.limit == LIMIT["STROKE"]
    q = robot.ik(robot.home)
    q[2] = -401.0
    f = robot.fk(q, check=False)
    assert f.status == CODE["JOINT_LIMIT"] and f.leg == 3 and f.limit == LIMIT["STROKE"]


def test_top_limits(robot):
    tilted = robot.home.copy()
    tilted[4] = np.radians(31.0)
    r = robot.ik(tilted, check=False)
    assert r.status == CODE["JOINT_LIMIT"] and r.limit == LIMIT["TILT"]
    high = robot.home.copy()
    high[3] = 450.0  # legs stretched beyond l_1 + l_2 = 400
    r = robot.ik(high, check=False)
    assert r.status == CODE["UNREACHABLE"] and r.leg == 4 and r.limit == LIMIT["LEG_REACH"]
    low = robot.home.copy()
    low[3] = 5.0  # platform nearly down on the base: theta_i1 would be about +41 deg
    r = robot.ik(low, check=False)
    assert r.status == CODE["JOINT_LIMIT"] and r.limit == LIMIT["ACTIVE_ANGLE"]
    q = robot.ik(robot.home)
    q[4] = np.radians(25.0)
    f = robot.fk(q, check=False)
    assert f.status == CODE["JOINT_LIMIT"] and f.leg == 5 and f.limit == LIMIT["ACTIVE_ANGLE"]


def test_s_joint_cone_limit(robot):
    """A pose within the tilt limit whose S joints leave their 40 deg cone."""
    pose = robot.home.copy()
    pose[3] = 395.0  # legs nearly straight: the upper links swing far from home
    r = robot.ik(pose, check=False)
    assert r.status == CODE["JOINT_LIMIT"] and r.limit == LIMIT["CONE"]


def test_cli_reports_geometry_errors(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n')
    assert main(["ik", "--geometry", str(bad), "--pose", "0 0 0 250 0 0"]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and "missing key" in err


def test_cli_reports_unreachable_pose(capsys):
    assert main(["ik", "--pose", "0 0 0 250 0.9 0"]) == 1
    assert "platform tilt" in capsys.readouterr().err


def test_cli_ik_fk_round_trip(capsys):
    import json

    assert main(["ik", "--pose", "10 -5 0.05 260 0.1 -0.05"]) == 0
    q = json.loads(capsys.readouterr().out)["actuators"]
    assert main(["fk", "--actuators", " ".join(map(repr, q))]) == 0
    pose = json.loads(capsys.readouterr().out)["pose"]
    assert np.allclose(pose, [10, -5, 0.05, 260, 0.1, -0.05], atol=1e-9)
