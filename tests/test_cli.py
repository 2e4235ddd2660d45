"""The command line as a user meets it: exit codes (one meaning each, as README's table
says), --version, python -m kinegen, a closed pipe, messages naming value and bound,
the degrees warning, batch ik/fk, and output folders named by geometry.

Values are compared with independent sources: the geometry file's own numbers, the
single-pose API for batch rows, the round trip ik -> fk, rotations built here.
"""

import json
import math
import subprocess
import sys
from importlib import resources

import numpy as np
import pytest

from kinegen import __version__, cli
from kinegen.cli import main

POSE = [10, -5, 0.05, 260, 0.1, -0.05]
BAD_TILT = [0, 0, 0, 250, 0.9, 0]


def _table_toml():
    import tomllib

    return tomllib.loads(resources.files("kinegen").joinpath("data/paper_table1.toml").read_text())


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"kinegen {__version__}"


def test_python_dash_m():
    res = subprocess.run(
        [sys.executable, "-m", "kinegen", "--version"], capture_output=True, text=True
    )
    assert res.returncode == 0 and res.stdout.strip() == f"kinegen {__version__}"


def test_exit_codes_mean_one_thing_each(tmp_path, capsys, monkeypatch):
    codes = {}
    codes["ok"] = main(["ik", "--pose", " ".join(map(str, POSE))])
    codes["kinematics"] = main(["ik", "--pose", " ".join(map(str, BAD_TILT))])
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n')
    codes["geometry"] = main(["ik", "--geometry", str(bad), "--pose", "0 0 0 250 0 0"])
    codes["usage: bad number"] = main(["ik", "--pose", "0 0 0 250 0 x"])
    codes["usage: count"] = main(["ik", "--pose", "0 0 0 250 0"])
    codes["usage: option"] = main(["ik", "--bogus"])
    codes["usage: samples 0"] = main(["build", "--samples", "0"])
    codes["file"] = main(["fk", "--input", str(tmp_path / "missing.csv")])
    # another geometry's output in the way of generate (refused before any derivation)
    (tmp_path / "out" / "paper_table1").mkdir(parents=True)
    manifest = {"geometry": "paper_table1", "geometry_sha256": "0" * 64, "files": []}
    (tmp_path / "out/paper_table1/MANIFEST.json").write_text(json.dumps(manifest))
    codes["output refused"] = main(["generate", "--out", str(tmp_path / "out")])
    monkeypatch.setattr("kinegen.build.build", lambda *a, **k: 1)
    codes["check failed"] = main(["build", "--samples", "5"])
    err = capsys.readouterr().err
    assert codes == {
        "ok": 0,
        "kinematics": 1,
        "geometry": 2,
        "usage: bad number": 64,
        "usage: count": 64,
        "usage: option": 64,
        "usage: samples 0": 64,
        "file": 4,
        "output refused": 4,
        "check failed": 3,
    }
    assert "value 6 'x' is not a number" in err
    assert "--samples must be a whole number >= 1, got 0" in err
    assert "another geometry named 'paper_table1'" in err
    assert "Traceback" not in err


def test_exit_codes_are_documented_in_the_readme():
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = readme.split("## Exit status", 1)[1].split("\n## ", 1)[0]
    for name in ("EXIT_OK", "EXIT_KINEMATICS", "EXIT_GEOMETRY", "EXIT_CHECK_FAILED"):
        assert f"| {getattr(cli, name)} |" in section, name
    for name in ("EXIT_OUTPUT", "EXIT_USAGE", "EXIT_INTERRUPTED"):
        assert f"| {getattr(cli, name)} |" in section, name


def test_limit_errors_name_the_value_and_the_bound(capsys):
    lo, hi = _table_toml()["bottom"]["stroke"][2]  # leg 3
    assert main(["fk", "--actuators", "0 0 500 0.5 -0.5 -0.5"]) == 1
    err = capsys.readouterr().err
    assert "leg 3" in err and "d_3 = 500 mm" in err and f"[{lo:g}, {hi:g}] mm" in err
    assert main(["ik", "--pose", " ".join(map(str, BAD_TILT))]) == 1
    err = capsys.readouterr().err
    # tilt of the platform normal: the z column of Rx(0.9) Ry(0) is (0, -sin, cos)
    tilt = math.degrees(math.acos(math.cos(0.9)))
    limit = _table_toml()["top"]["tilt_limit_deg"]
    assert f"tilt = {tilt:.6g} deg" in err and f"allowed <= {limit:g} deg" in err


def test_an_angle_in_degrees_is_warned_about(capsys):
    assert main(["ik", "--pose", "0 0 20 250 0 0"]) == 0  # 20 rad is a valid angle...
    err = capsys.readouterr().err
    assert "phi = 20 looks like degrees" in err and "0.349066 rad" in err
    assert main(["ik", "--pose", " ".join(map(str, POSE))]) == 0
    assert "degrees" not in capsys.readouterr().err


def _csv(text):
    lines = text.strip().splitlines()
    head = lines[0].split(",")
    return head, [dict(zip(head, line.split(","), strict=True)) for line in lines[1:]]


def test_ik_batch_from_csv_stdin_matches_single_calls(robot, capsys, monkeypatch):
    import io

    rows = [POSE, BAD_TILT, [0, 0, 0, 250, 0, 0]]
    text = "p_x,p_y,phi,q_z,psi_x,psi_y\n" + "\n".join(",".join(map(str, r)) for r in rows)
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(text.encode())))
    assert main(["ik", "--input", "-"]) == 1  # one row fails: exit 1, every row written
    head, out = _csv(capsys.readouterr().out)
    assert head[:6] == list(cli.ACTUATOR_NAMES) and len(out) == 3
    for row, pose in zip(out, rows, strict=True):
        r = robot.ik(np.array(pose, float), check=False)
        if int(r.status) == 0:
            assert row["status"] == "OK"
            got = [float(row[n]) for n in cli.ACTUATOR_NAMES]
            assert got == r.value.tolist()
        else:
            assert row["status"] == "JOINT_LIMIT" and "platform tilt" in row["message"]


def test_fk_batch_from_npy_round_trips_ik(robot, tmp_path, capsys, rng):
    from kinegen.reference import sample_poses

    poses = sample_poses(robot, 50, rng)
    np.save(tmp_path / "q.npy", robot.ik(poses))
    assert main(["fk", "--input", str(tmp_path / "q.npy"), "--format", "jsonl"]) == 0
    out = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    got = np.array([[row[n] for n in cli.POSE_NAMES] for row in out])
    assert np.abs(got - poses).max() < 1e-9
    tips = np.array([[row[n] for n in cli.TIP] for row in out])
    assert np.allclose(tips, robot.needle_tip(poses), atol=1e-12)


def test_fk_batch_track_follows_a_trajectory(robot, tmp_path, capsys):
    t = np.linspace(0, 1, 20)[:, None]
    poses = robot.home + t * np.array([20, -10, 0.1, 15, 0.05, -0.05])
    path = tmp_path / "q.csv"
    path.write_text("\n".join(" ".join(map(repr, q)) for q in robot.ik(poses).tolist()))
    assert main(["fk", "--input", str(path), "--track", "--previous", "0 0 0 250 0 0"]) == 0
    _, out = _csv(capsys.readouterr().out)
    got = np.array([[float(row[n]) for n in cli.POSE_NAMES] for row in out])
    assert np.abs(got - poses).max() < 1e-9


def test_batch_input_errors_name_the_line(tmp_path, capsys):
    path = tmp_path / "q.csv"
    path.write_text("d_1,d_2,d_3,theta_11,theta_21,theta_31\n1,2,3,4,5,6\n1,2,3\n")
    assert main(["fk", "--input", str(path)]) == 64
    assert "q.csv: line 3: 6 numbers" in capsys.readouterr().err
    path.write_text("np.float64(1) 2 3 4 5 6\n1 2 3 4 5 6\n")  # not a header: refused
    assert main(["fk", "--input", str(path)]) == 64
    assert "line 1: not 6 numbers" in capsys.readouterr().err
    np.save(tmp_path / "bad.npy", np.zeros((3, 5)))
    assert main(["fk", "--input", str(tmp_path / "bad.npy")]) == 64
    assert "shape (m, 6)" in capsys.readouterr().err


def test_a_closed_pipe_ends_quietly(tmp_path):
    """`kinegen ik --input big.csv | head -1`: exit 0, no BrokenPipeError traceback."""
    row = " ".join(map(str, POSE))
    (tmp_path / "big.csv").write_text((row + "\n") * 20000)  # ~3 MB of output
    proc = subprocess.Popen(
        [sys.executable, "-m", "kinegen", "ik", "--input", str(tmp_path / "big.csv")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.readline()
    proc.stdout.close()  # the reader goes away, as head does
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0, err
    assert "Traceback" not in err and "BrokenPipe" not in err


@pytest.mark.parametrize("command", ["simulate", "workspace", "plan"])
def test_outputs_are_named_by_geometry(command, tmp_path):
    examples = __import__("pathlib").Path(__file__).resolve().parents[1] / "examples"
    for geometry, name in ((None, "paper_table1"), (examples / "asymmetric.toml", "asymmetric")):
        argv = [command] + (["--geometry", str(geometry)] if geometry else [])
        args = cli.parser().parse_args(argv)
        cli._default_out(args)
        assert args.out == f"out/{command}/{name}"


def test_backend_names_are_the_backends():
    from kinegen.backends import BACKENDS

    assert list(cli.BACKEND_NAMES) == list(BACKENDS)


def test_help_of_every_subcommand(capsys):
    for command in ("generate", "build", "ik", "fk", "plan", "simulate", "workspace"):
        assert main([command, "--help"]) == 0
        assert "--quiet" in capsys.readouterr().out
