"""Tests for kinegen.geometry: the TOML format, its validation and the home check."""

import hashlib
import math
from importlib import resources

import numpy as np
import pytest

from kinegen.geometry import (
    Geometry,
    GeometryError,
    default_geometry,
    geometry_from_dict,
    home_actuators,
    load_geometry,
)

DEFAULT_TEXT = resources.files("kinegen").joinpath("data/paper_table1.toml").read_text("utf-8")


def _edit(old: str, new: str, text: str = DEFAULT_TEXT) -> str:
    assert text.count(old) == 1, f"fixture edit {old!r} is not unique in the default file"
    return text.replace(old, new)


def _write(tmp_path, text: str, name: str = "geom_case.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# ---------------------------------------------------------------- the default geometry


def test_default_matches_robot_md_table():
    g = default_geometry()
    assert isinstance(g, Geometry)
    assert g.name == "paper_table1"
    assert g.source == "<default: paper_table1>"
    # Typed from ROBOT.md's "Default geometry" table and frame description.
    assert g.top.base_radius == pytest.approx((32 * math.sqrt(3),) * 3, abs=1e-4)
    assert g.top.platform_radius == (60.0,) * 3
    assert g.top.lower_link == (200.0,) * 3 and g.top.upper_link == (200.0,) * 3
    assert g.top.base_angle_deg == g.top.platform_angle_deg == (0.0, 120.0, 240.0)
    assert g.top.active_angle_zero_deg == (0.0, 0.0, 0.0) and g.top.symmetric
    assert g.bottom.rail_width == 320.0
    assert g.bottom.rod_lengths == (250.0, 200.0, 200.0)
    assert g.bottom.rail_direction == (0.0, 1.0)
    assert g.bottom.slider_reference == ((160.0, 0.0), (-160.0, 0.0), (-160.0, 0.0))
    assert g.bottom.platform_joints == ((50.0, 0.0), (-50.0, 0.0), (-50.0, 0.0))
    assert g.bottom.stroke == ((-400.0, 400.0),) * 3
    assert g.top.active_angle == pytest.approx((-100 * math.pi / 180, 20 * math.pi / 180))
    assert g.top.s_joint_cone == pytest.approx(40 * math.pi / 180)
    assert g.top.tilt_limit == pytest.approx(30 * math.pi / 180)
    assert g.needle_length == 120.0
    assert g.home == (0.0, 0.0, 0.0, 250.0, 0.0, 0.0)
    raw = resources.files("kinegen").joinpath("data/paper_table1.toml").read_bytes()
    assert g.sha256 == hashlib.sha256(raw).hexdigest()


# The default file is pinned byte for byte: an edit changes every generated module,
# the committed generated/ and the documented numbers, so it must be deliberate (update
# ROBOT.md's table, the docs and this hash together). Its values are checked against
# ROBOT.md's table independently in test_default_matches_robot_md_table.
DEFAULT_SHA256 = "8b60eb92c188a8ea9de27a425c1ced4de162372bbddb9aec7c8b4f1ece4f7222"


def test_default_file_is_pinned_byte_for_byte():
    raw = resources.files("kinegen").joinpath("data/paper_table1.toml").read_bytes()
    assert hashlib.sha256(raw).hexdigest() == DEFAULT_SHA256


def test_numeric_values_keys_and_values():
    nv = default_geometry().numeric_values()
    expected = {
        **{f"u{i}_{c}": v for i in (1, 2, 3) for c, v in (("x", 0.0), ("y", 1.0))},
        "a1_x": 160.0,
        "a1_y": 0.0,
        "a2_x": -160.0,
        "a2_y": 0.0,
        "a3_x": -160.0,
        "a3_y": 0.0,
        "b1_x": 50.0,
        "b1_y": 0.0,
        "b2_x": -50.0,
        "b2_y": 0.0,
        "b3_x": -50.0,
        "b3_y": 0.0,
        "rho_1": 250.0,
        "rho_2": 200.0,
        "rho_3": 200.0,
        "needle_length": 120.0,
        "plane_sign": 1.0,
    }
    for i, angle in enumerate((0.0, 120.0, 240.0), start=1):  # per-leg top symbols
        expected |= {f"r_b{i}": 55.4256, f"r_c{i}": 60.0, f"l_1{i}": 200.0, f"l_2{i}": 200.0}
        expected |= {f"alpha_deg_{i}": angle, f"beta_deg_{i}": angle, f"o_deg_{i}": 0.0}
    assert nv == expected
    assert all(type(v) is float for v in nv.values())


def test_home_actuators_match_robot_md():
    d1, d2, d3, t1, t2, t3 = home_actuators(default_geometry())
    assert (d1, d2, d3) == pytest.approx((-224.4994, 167.0329, -167.0329), abs=1e-4)
    for t in (t1, t2, t3):
        assert math.degrees(t) == pytest.approx(-37.6416, abs=1e-4)


def test_home_actuators_sides_pick_the_other_root():
    d = home_actuators(default_geometry(), sides=(-1, 1, -1))[:3]
    assert d == pytest.approx((224.4994, -167.0329, 167.0329), abs=1e-4)
    with pytest.raises(ValueError):
        home_actuators(default_geometry(), sides=(1, 0, 1))


def test_tilted_home_keeps_each_s_joint_in_its_leg_plane(tmp_path):
    # Independent check of the parasitic q_x, q_y, psi_z used by the loader's home check.
    text = _edit("psi_x_deg = 0.0", "psi_x_deg = 12.0")
    text = _edit("psi_y_deg = 0.0", "psi_y_deg = -7.0", text)
    g = load_geometry(_write(tmp_path, text))
    _, _, _, q_z, px, py = g.home
    pz = math.atan2(-math.sin(px) * math.sin(py), math.cos(px) + math.cos(py))

    def rx(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])

    def ry(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])

    def rz(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

    R = rx(px) @ ry(py) @ rz(pz)
    rc = g.top.platform_radius[0]  # the paper's design: equal legs (Eqs. 13-14)
    q = np.array([rc / 2 * (R[0, 0] - R[1, 1]), -rc * R[1, 0], q_z])
    thetas = home_actuators(g)[3:]
    for i, alpha in enumerate((0.0, 2 * math.pi / 3, 4 * math.pi / 3)):
        o3 = q + R @ (rz(alpha) @ np.array([rc, 0.0, 0.0]))
        tangent = np.array([-math.sin(alpha), math.cos(alpha), 0.0])
        assert abs(o3 @ tangent) < 1e-9
        # Rebuild O_i3 from theta_i1 and check the upper link has length l_2.
        e = np.array([math.cos(alpha), math.sin(alpha), 0.0])
        z = np.array([0.0, 0.0, 1.0])
        knee = g.top.base_radius[i] * e + g.top.lower_link[i] * (
            math.cos(thetas[i]) * e - math.sin(thetas[i]) * z
        )
        assert np.linalg.norm(o3 - knee) == pytest.approx(g.top.upper_link[i], abs=1e-9)
    assert len({round(t, 9) for t in thetas}) > 1  # tilted: legs differ


# ---------------------------------------------------------------- round trip


def test_round_trip_modified_file(tmp_path):
    text = _edit('name = "paper_table1"', 'name = "bench_v2"')
    text = _edit("needle_length = 120.0", "needle_length = 95", text)  # int accepted
    text = _edit("rail_direction = [0.0, 1.0]", "rail_direction = [0.0, 2.5]", text)
    text = _edit("rod_lengths = [250.0, 200.0, 200.0]", "rod_lengths = [260.0, 210, 205.0]", text)
    text = _edit("phi_deg = 0.0", "phi_deg = 5.0", text)
    text = _edit("p_y = 0.0", "p_y = 10.0", text)
    path = _write(tmp_path, text, "bench_v2.toml")
    g = load_geometry(path)
    assert g.name == "bench_v2"
    assert g.needle_length == 95.0 and isinstance(g.needle_length, float)
    assert g.bottom.rail_direction == (0.0, 1.0)  # normalised
    assert g.bottom.rod_lengths == (260.0, 210.0, 205.0)
    assert g.home[1] == 10.0
    assert g.home[2] == pytest.approx(math.radians(5.0))
    assert g.source == str(path)
    assert g.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert g.numeric_values()["rho_2"] == 210.0
    # str path and PathLike give the same geometry
    assert load_geometry(str(path)) == g


def test_general_rail_direction_loads(tmp_path):
    # Rotate the whole bottom module by 30 deg: rails along (-sin, cos), still consistent.
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    text = _edit("rail_direction = [0.0, 1.0]", f"rail_direction = [{-s!r}, {c!r}]")
    text = _edit(
        "slider_reference = [[160.0, 0.0], [-160.0, 0.0], [-160.0, 0.0]]",
        f"slider_reference = [[{160 * c!r}, {160 * s!r}], [{-160 * c!r}, {-160 * s!r}], "
        f"[{-160 * c!r}, {-160 * s!r}]]",
        text,
    )
    text = _edit("phi_deg = 0.0", "phi_deg = 30.0", text)
    g = load_geometry(_write(tmp_path, text))
    d = home_actuators(g)[:3]
    assert d == pytest.approx((-224.4994, 167.0329, -167.0329), abs=1e-4)


def test_per_slider_rail_directions_load_and_move_the_home_sliders(tmp_path):
    """Slider 2's rail 0.5 deg off y_s: its home displacement is that of the hand
    computation along the turned rail (w.u_2 - sqrt(rho^2 - (w x u_2)^2)), the others as
    the default; one direction written three times is the default geometry."""
    a = math.radians(90.5)
    u2 = (math.cos(a), math.sin(a))
    text = _edit(
        "rail_direction = [0.0, 1.0]",
        f"rail_direction = [[0.0, 1.0], [{u2[0]!r}, {u2[1]!r}], [0.0, 1.0]]",
    )
    g = load_geometry(_write(tmp_path, text))
    assert g.bottom.directions[1] == pytest.approx(u2)
    w = (-50.0 + 160.0, 0.0)  # B_2 - a_2 at home
    wu, wx = w[0] * u2[0] + w[1] * u2[1], w[0] * u2[1] - w[1] * u2[0]
    d = home_actuators(g)[:3]
    assert d[1] == pytest.approx(wu + math.sqrt(200.0**2 - wx**2), abs=1e-9)  # side -1
    assert (d[0], d[2]) == pytest.approx((-224.4994, -167.0329), abs=1e-4)
    same = _edit("rail_direction = [0.0, 1.0]", "rail_direction = [[0, 1], [0, 1], [0, 1]]")
    assert load_geometry(_write(tmp_path, same)).numeric_values() == (
        default_geometry().numeric_values()
    )


@pytest.mark.parametrize(
    "value, fragments",
    [
        ("[[0.0, 1.0], [0.0, 1.0]]", ["bottom.rail_direction", "3"]),
        ("[[0.0, 1.0], [0.0, 0.0], [0.0, 1.0]]", ["bottom.rail_direction[1]", "nonzero"]),
        ("[[0.0, 1.0], [0.0, 1.0, 0.0], [0.0, 1.0]]", ["bottom.rail_direction[1]"]),
        ("[[0.0, 1.0], [0.5, 1.0], [0.0, 1.0]]", ["bottom.rail_direction", "10 deg"]),
    ],
)
def test_bad_per_slider_rail_directions_are_named(tmp_path, value, fragments):
    text = _edit("rail_direction = [0.0, 1.0]", f"rail_direction = {value}")
    with pytest.raises(GeometryError) as err:
        load_geometry(_write(tmp_path, text))
    assert all(f in str(err.value) for f in fragments), str(err.value)


def test_geometry_from_dict_uses_given_source():
    import tomllib

    data = tomllib.loads(DEFAULT_TEXT)
    g = geometry_from_dict(data, "mem.toml", "abc")
    assert g.source == "mem.toml" and g.sha256 == "abc"
    data["bottom"]["rod_lengths"][2] = -5.0
    with pytest.raises(GeometryError) as ei:
        geometry_from_dict(data, "my.toml", "abc")
    assert str(ei.value) == "my.toml: bottom.rod_lengths[2]: must be a positive length, got -5.0"
    assert ei.value.key == "bottom.rod_lengths[2]"


# ---------------------------------------------------------------- bad files

R1 = "rod_lengths = [250.0, 200.0, 200.0]"

BAD_CASES = [
    # id, (old, new) edit or full text, fragments the message must contain
    ("invalid-toml", ("p_x = 0.0", "p_x = = 0.0"), ["invalid TOML", "line 24"]),
    ("missing-key", ("needle_length = 120.0", ""), ["needle_length", "missing key"]),
    (
        "rod-side-not-sign",
        ("rod_sides = [1, -1, 1]", "rod_sides = [1, 0, 1]"),
        ["bottom.rod_sides[1]", "+1 or -1"],
    ),
    (
        "home-slider-outside-stroke-on-its-side",
        ("[-400.0, 400.0]]", "[-100.0, 400.0]]"),
        ["bottom.stroke[2]", "outside the stroke"],
    ),
    ("missing-table", ("[home]", "[homme]"), ["homme", "unknown key"]),
    ("unknown-key", (R1, R1 + "\nrod_lenghts = [1.0]"), ["bottom.rod_lenghts", "unknown key"]),
    ("bool-not-number", ("needle_length = 120.0", "needle_length = true"), ["needle_length"]),
    (
        "string-in-array",
        (R1, 'rod_lengths = [250.0, "200", 200.0]'),
        ["bottom.rod_lengths[1]", "must be a number"],
    ),
    (
        "table-not-number",
        ("q_z = 250.0", "q_z = {value = 250.0}"),
        ["home.q_z", "must be a number"],
    ),
    (
        "array-length",
        (R1, "rod_lengths = [250.0, 200.0]"),
        ["bottom.rod_lengths", "3 lengths, got 2"],
    ),
    (
        "point-length",
        ("[-50.0, 0.0], [-50.0, 0.0]]", "[-50.0, 0.0], [-50.0]]"),
        ["bottom.platform_joints[2]", "2 numbers"],
    ),
    ("nan", (R1, "rod_lengths = [250.0, nan, 200.0]"), ["bottom.rod_lengths[1]", "finite"]),
    ("inf", ("q_z = 250.0", "q_z = inf"), ["home.q_z", "finite"]),
    (
        "negative-rod",
        (R1, "rod_lengths = [250.0, 200.0, -5.0]"),
        ["bottom.rod_lengths[2]", "must be a positive length, got -5.0"],
    ),
    (
        "zero-link",
        ("lower_link = 200.0", "lower_link = 0"),
        ["top.lower_link", "positive length"],
    ),
    ("zero-needle", ("needle_length = 120.0", "needle_length = -1"), ["needle_length"]),
    (
        "zero-rail-direction",
        ("rail_direction = [0.0, 1.0]", "rail_direction = [0.0, 0.0]"),
        ["bottom.rail_direction", "nonzero"],
    ),
    (
        "stroke-min-ge-max",
        ("stroke = [[-400.0, 400.0], [-400.0, 400.0]", "stroke = [[-400.0, 400.0], [400.0, 400.0]"),
        ["bottom.stroke[1]", "min < max"],
    ),
    (
        "angle-range-min-ge-max",
        ("active_angle_deg = [-100.0, 20.0]", "active_angle_deg = [20.0, -100.0]"),
        ["top.active_angle_deg", "min < max"],
    ),
    (
        "cone-90",
        ("s_joint_cone_deg = 40.0", "s_joint_cone_deg = 90.0"),
        ["top.s_joint_cone_deg", "(0, 90)"],
    ),
    (
        "tilt-0",
        ("tilt_limit_deg = 30.0", "tilt_limit_deg = 0.0"),
        ["top.tilt_limit_deg", "(0, 90)"],
    ),
    (
        "name-not-c-identifier",
        ('name = "paper_table1"', 'name = "Paper-1"'),
        ["name", "C identifier"],
    ),
    ("name-not-string", ('name = "paper_table1"', "name = 3"), ["name", "must be a string"]),
    (
        "rail-width-inconsistent",
        ("rail_width = 320.0", "rail_width = 300.0"),
        ["bottom.rail_width", "apart"],
    ),
    (
        "leg-cannot-reach-rail",
        (R1, "rod_lengths = [100.0, 200.0, 200.0]"),
        ["home", "leg 1 cannot reach its rail at the home pose", "rail line, 110.0"],
    ),
    (
        "home-outside-stroke",
        ("stroke = [[-400.0, 400.0],", "stroke = [[-100.0, 100.0],"),
        ["bottom.stroke[0]", "leg 1"],
    ),
    (
        "top-cannot-reach",
        ("q_z = 250.0", "q_z = 450.0"),
        ["home", "top leg 1 cannot reach its spherical joint at the home pose"],
    ),
    (
        "active-angle-outside-limit",
        ("active_angle_deg = [-100.0, 20.0]", "active_angle_deg = [-30.0, 20.0]"),
        ["top.active_angle_deg", "top leg 1", "-37.6416", "[-30, 20]"],
    ),
]


@pytest.mark.parametrize(
    "edit, fragments", [c[1:] for c in BAD_CASES], ids=[c[0] for c in BAD_CASES]
)
def test_bad_file_raises(tmp_path, edit, fragments):
    path = _write(tmp_path, _edit(*edit), "bad_geom.toml")
    with pytest.raises(GeometryError) as ei:
        load_geometry(path)
    msg = str(ei.value)
    assert isinstance(ei.value, ValueError)
    assert msg.startswith(f"{path}: ")
    for frag in fragments:
        assert frag in msg, msg


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.toml"
    with pytest.raises(GeometryError) as ei:
        load_geometry(path)
    assert "nowhere.toml" in str(ei.value) and "not found" in str(ei.value)
