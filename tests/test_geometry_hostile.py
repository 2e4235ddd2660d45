"""Hostile and careless geometry files: every one is a GeometryError naming the file, the
key and the problem (exit 2 from the CLI, no traceback), reading is bounded, home must be
a usable pose, and the same robot in micrometres solves as it does in millimetres."""

import os
import tomllib
from importlib import resources

import numpy as np
import pytest

from kinegen import cbuild, render
from kinegen.cli import main
from kinegen.geometry import GeometryError, load_geometry
from kinegen.robot import Robot, load_numpy_module

DEFAULT_TEXT = resources.files("kinegen").joinpath("data/paper_table1.toml").read_text("utf-8")
LENGTH_KEYS = {
    "needle_length",
    "rail_width",
    "slider_reference",
    "platform_joints",
    "rod_lengths",
    "stroke",
    "base_radius",
    "platform_radius",
    "lower_link",
    "upper_link",
    "p_x",
    "p_y",
    "q_z",
}


def _toml(value):
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return f'"{value}"' if isinstance(value, str) else repr(value)


def scaled_text(factor, name):
    """The default geometry with every length multiplied by factor (angles kept)."""
    data = tomllib.loads(DEFAULT_TEXT)
    data["name"] = name

    def scale(key, v):
        if key not in LENGTH_KEYS:
            return v
        return [scale(key, x) for x in v] if isinstance(v, list) else v * factor

    lines = [f"{k} = {_toml(scale(k, v))}" for k, v in data.items() if not isinstance(v, dict)]
    for table, items in data.items():
        if isinstance(items, dict):
            lines.append(f"[{table}]")
            lines += [f"{k} = {_toml(scale(k, v))}" for k, v in items.items()]
    return "\n".join(lines) + "\n"


def _edit(old, new, text=DEFAULT_TEXT):
    assert text.count(old) == 1, old
    return text.replace(old, new)


def _cli_fails(path, capsys):
    """The CLI's exit code and message for a geometry file."""
    code = main(["ik", "--geometry", os.fspath(path), "--pose", "0 0 0 250 0 0"])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err


CASES = {
    # name: (edits, key named, words of the problem)
    "zero_size_platform": (
        [
            (
                "platform_joints = [[50.0, 0.0], [-50.0, 0.0], [-50.0, 0.0]]",
                "platform_joints = [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]",
            )
        ],
        "bottom.platform_joints",
        "degenerate",
    ),
    "tiny_platform_radius": (
        [("platform_radius = 60.0", "platform_radius = 1e-300")],
        "top.platform_radius",
        "degenerate",
    ),
    "psi_x_180": ([("psi_x_deg = 0.0", "psi_x_deg = 180.0")], "home.psi_x_deg", "(-180, 180)"),
    "psi_x_beyond_tilt": ([("psi_x_deg = 0.0", "psi_x_deg = 35.0")], "top.tilt_limit_deg", "tilt"),
    "singular_home": (
        [("rod_lengths = [250.0, 200.0, 200.0]", "rod_lengths = [110.0, 110.0, 110.0]")],
        "bottom.rod_lengths[0]",
        "singularity",
    ),
    "float_overflow": (
        [("needle_length = 120.0", "needle_length = 1e308")],
        "needle_length",
        "1e+09",
    ),
    "integer_overflow": (
        [("needle_length = 120.0", "needle_length = 1" + "0" * 400)],
        "needle_length",
        "digits",
    ),
    "infinite": ([("rail_width = 320.0", "rail_width = inf")], "bottom.rail_width", "finite"),
    "long_name": (
        [('name = "paper_table1"', 'name = "' + "a" * 240 + '"')],
        "name",
        "32 characters",
    ),
    "colliding_name": ([('name = "paper_table1"', 'name = "a_bottom"')], "name", "reserved"),
    "double_underscore": (
        [('name = "paper_table1"', 'name = "a__b"')],
        "name",
        "single underscores",
    ),
    "home_at_stroke_end": (
        [("stroke = [[-400.0, 400.0],", "stroke = [[-224.4994, 400.0],")],
        "bottom.stroke[0]",
        "stroke",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_hostile_values_are_geometry_errors(tmp_path, capsys, case):
    edits, key, words = CASES[case]
    text = DEFAULT_TEXT
    for old, new in edits:
        text = _edit(old, new, text)
    path = tmp_path / f"{case}.toml"
    path.write_text(text)
    with pytest.raises(GeometryError) as err:
        load_geometry(path)
    assert err.value.source == str(path) and err.value.key == key, str(err.value)
    assert words in err.value.problem
    code, msg = _cli_fails(path, capsys)
    assert code == 2 and str(path) in msg and key in msg


@pytest.mark.parametrize("factor", [1e300, 1e-300])
def test_huge_and_tiny_scales(tmp_path, capsys, factor):
    path = tmp_path / "scaled.toml"
    path.write_text(scaled_text(factor, "scaled"))
    with pytest.raises(GeometryError, match="length bound|smallest supported scale"):
        load_geometry(path)
    assert _cli_fails(path, capsys)[0] == 2


def test_deep_nesting(tmp_path, capsys):
    path = tmp_path / "deep.toml"
    path.write_text("x = " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(GeometryError, match="nested too deep"):
        load_geometry(path)
    assert _cli_fails(path, capsys)[0] == 2


def test_reading_is_bounded(tmp_path, capsys):
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)  # opening it for reading would wait for a writer for ever
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * (2 << 20))
    for path, words in [
        (fifo, "not a regular file"),
        ("/dev/zero", "not a regular file"),
        (tmp_path, "a directory"),
        (big, "larger than"),
        (tmp_path / "missing.toml", "file not found"),
    ]:
        with pytest.raises(GeometryError, match=words):
            load_geometry(path)
        code, msg = _cli_fails(path, capsys)
        assert code == 2 and words in msg


def test_a_name_word_can_be_any_unreserved_word(tmp_path):
    path = tmp_path / "ok.toml"
    path.write_text(_edit('name = "paper_table1"', 'name = "top_rig_2"'))  # first word free
    assert load_geometry(path).name == "top_rig_2"


def _ik_fk_errors(robot, poses, unit):
    scale = np.array([unit, unit, 1.0, unit, 1.0, 1.0])
    ik = robot.ik(poses * scale, check=False)
    ok = ik.status == 0
    fk = robot.fk(ik.value[ok], check=False)
    return ok, fk.status, np.abs(fk.value - poses[ok] * scale) / scale


@pytest.fixture(scope="module")
def robot_um(tmp_path_factory):
    """The default geometry with every length x1000 (micrometres), NumPy and C rendered
    from one derivation: (Robot, its C folder)."""
    tmp = tmp_path_factory.mktemp("um")
    path = tmp / "robot_um.toml"
    path.write_text(scaled_text(1000.0, "robot_um"))
    g = load_geometry(path)
    render.generate(g, tmp / "gen", backends=["python", "c"])
    return Robot(g, load_numpy_module(g, tmp / "gen")), tmp / "gen" / "robot_um" / "c"


def test_same_robot_in_mm_and_um(robot, robot_um):
    """Length tolerances follow the geometry's scale: x1000 solves the same poses."""
    rng = np.random.default_rng(7)
    lo, hi = np.array([-150, -150, -0.5, 200, -0.4, -0.4]), np.array([150, 150, 0.5, 300, 0.4, 0.4])
    poses = rng.uniform(lo, hi, (2000, 6))
    ok_mm, st_mm, err_mm = _ik_fk_errors(robot, poses, 1.0)
    ok_um, st_um, err_um = _ik_fk_errors(robot_um[0], poses, 1000.0)
    assert ok_mm.sum() > 1000 and (ok_mm == ok_um).all()
    assert (st_mm == 0).all() and (st_um == 0).all()  # before: 1,517 of 2,000 failed in um
    assert err_mm.max() < 1e-7 and err_um.max() < 1e-7  # mm and rad, both units


@pytest.mark.skipif(cbuild.find_compiler() is None, reason="no C compiler found")
def test_same_robot_in_um_in_c(robot_um, tmp_path):
    c = cbuild.load(cbuild.compile_shared(robot_um[1], tmp_path), "robot_um")
    rng = np.random.default_rng(8)
    poses = rng.uniform(
        [-150, -150, -0.5, 200, -0.4, -0.4], [150, 150, 0.5, 300, 0.4, 0.4], (500, 6)
    )
    poses *= np.array([1000.0, 1000.0, 1.0, 1000.0, 1.0, 1.0])
    ik = c.batch("ik", poses)
    ok = ik.status == 0
    fk = c.batch("fk", ik.values[0][ok])
    assert ok.sum() > 250 and (fk.status == 0).all()  # before: most rows failed FK in um
    err = np.abs(fk.values[0] - poses[ok]) / np.array([1000.0, 1000.0, 1.0, 1000.0, 1.0, 1.0])
    assert err.max() < 1e-7


def test_garbage_manifest_is_not_trusted(tmp_path):
    from kinegen.cache import manifest_digest as _manifest_digest

    for text in ["", "garbage", "[1, 2]", '{"inputs_sha256": 3}']:
        (tmp_path / "MANIFEST.json").write_text(text)
        assert _manifest_digest(tmp_path / "MANIFEST.json") is None
    assert _manifest_digest(tmp_path / "missing.json") is None
