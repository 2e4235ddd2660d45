"""The reachable workspace (kinegen.workspace), against edges derived by hand.

Default geometry, bottom at phi = 0: B_2 = (p_x - 50, p_y) must stay right of rail 2
(x = -160), so p_x > -110; rod 2 (200 mm) must reach rail 2, so p_x - 50 + 160 <= 200,
p_x <= 90. At p_x = 0 the rods' rail offsets are 110 mm, so the sliders sit
sqrt(250^2 - 110^2) = 224.50 and sqrt(200^2 - 110^2) = 167.03 mm from p_y; the
strokes (+-400) give p_y in [-400 + 224.50, 400 - 167.03] = [-175.50, 232.97].
Top at psi = 0 (S joints 60 - 55.4256 = 4.5744 mm outside the base joints): the
lowest q_z has theta_i1 = +20 deg, q_z = sqrt(200^2 - (200 cos 20 - 4.5744)^2) -
200 sin 20 = 11.45 mm; the highest has the upper link 40 deg (the cone) from its
home direction theta_i2 = -140.26 deg.
"""

import math

import numpy as np
import pytest
from pictures import colormap_fraction

from kinegen import workspace as ws


def test_bottom_edges_at_phi_0_match_hand_values(robot):
    x = np.arange(-130.0, 110.0 + 0.5, 1.0)
    y = np.arange(-250.0, 250.0 + 0.5, 1.0)
    _, s = ws.bottom_summary(robot, x, y, 0.0)
    assert s["x_at_y0"] == [-109.0, 89.0]  # (-110, 90) open at the singular edges
    ry = math.sqrt(250**2 - 110**2), math.sqrt(200**2 - 110**2)
    assert s["y_at_x0"] == [math.ceil(-400 + ry[0]), math.floor(400 - ry[1])]  # [-175, 232]


def test_bottom_x_edges_are_type_two_singularities(robot):
    """At p_x = -110 rods 2 and 3 lie along rail 2, collinear through B_2; at p_x = 90
    they lie across it, on one line: det A -> 0 at both, and cond(J_pose) grows."""
    x = np.array([-109.9, -109.0, -100.0, -60.0, 0.0, 40.0, 89.0, 89.9])
    g = ws.bottom_grid(robot, 0.0, x, np.array([0.0]))
    cond, det = g["cond"][0], g["det"][0]
    assert g["reach"].all()
    assert cond[4] < 3 and cond[0] > 1000 and cond[-1] > 10 * cond[5]
    assert (np.diff(cond[:5]) < 0).all()  # growing toward the left edge
    assert det[0] < 1e-3 and det[-1] < 0.1 and det[4] == pytest.approx(1.0)


def test_other_modes_are_hatched_not_counted(robot):
    x = np.array([-130.0, 0.0])  # -130: the common joint beyond rail 2
    g = ws.bottom_grid(robot, 0.0, x, np.array([0.0]))
    assert g["other"][0].tolist() == [True, False]
    assert g["reach"][0].tolist() == [False, True]


def test_top_q_z_range_matches_hand_values(robot):
    dr = 60.0 - 55.4256
    t20 = math.radians(20.0)
    low = math.sqrt(200**2 - (200 * math.cos(t20) - dr) ** 2) - 200 * math.sin(t20)
    th2 = math.radians(-140.2619 + 40.0)  # upper link at the edge of its cone
    knee_e = dr - 200 * math.cos(th2)
    high = math.sqrt(200**2 - knee_e**2) - 200 * math.sin(th2)
    r = ws.qz_range(robot, n=45001)  # 0.01 mm steps
    assert r["min"] == pytest.approx(low, abs=0.02)
    assert r["max"] == pytest.approx(high, abs=0.02)
    assert "active angle" in r["below"] and "cone" in r["above"]


def test_top_tilt_at_home_height_is_the_tilt_limit(robot):
    psi = np.radians(np.arange(-35.0, 35.0 + 0.125, 0.25))
    _, s = ws.top_summary(robot, 250.0, psi)
    limit = math.degrees(robot.geometry.top.tilt_limit)
    assert s["max_tilt_deg"] == pytest.approx(limit, abs=0.3)
    assert s["tilt_all_directions_deg"] == pytest.approx(limit, abs=0.3)
    assert set(s["edge_limits"]) == {"tilt"}


def _hand_det_a(robot, x, phi):
    """det A, rows [c_i, (R b_i) x c_i], at (x, 0, phi), sliders on the home sides (rule
    1), all from the geometry by hand."""
    b = robot.geometry.bottom
    u = np.array(b.rail_direction)
    c, s_ = math.cos(phi), math.sin(phi)
    rows = []
    for (ax, ay), (bx, by), rho, side in zip(
        b.slider_reference, b.platform_joints, b.rod_lengths, b.rod_sides, strict=True
    ):
        rb = np.array([c * bx - s_ * by, s_ * bx + c * by])
        w = np.array([x, 0.0]) + rb - np.array([ax, ay])
        across = w[0] * u[1] - w[1] * u[0]
        ci = w - (w @ u - side * math.sqrt(rho * rho - across * across)) * u
        rows.append([ci[0], ci[1], rb[0] * ci[1] - rb[1] * ci[0]])
    return float(np.linalg.det(np.array(rows)))


def test_report_pictures_and_numbers(robot, tmp_path):
    s = ws.report(robot, tmp_path, step_mm=8.0, step_deg=2.0)
    assert [b["phi_deg"] for b in s["bottom"]] == list(ws.BOTTOM_PHI_DEG)
    assert all(b["area_mm2"] > 1e4 for b in s["bottom"])
    curve = s["bottom_singular_x_at_y0"]
    assert [c["phi_deg"] for c in curve] == [-50.0, -45.0, -40.0, -35.0, -30.0]  # -60: x* < -140
    for c in curve:  # det A from the geometry by hand changes sign at x*
        dets = [_hand_det_a(robot, c["x_star"] + dx, math.radians(c["phi_deg"])) for dx in (-1, 1)]
        assert dets[0] * dets[1] < 0, c
        at = _hand_det_a(robot, c["x_star"], math.radians(c["phi_deg"]))
        assert abs(at) < 1e-6 * max(abs(d) for d in dets), (c, at, dets)
    for png in s["images"]:
        path = tmp_path / png.split("/")[-1]
        # the condition-number maps (viridis) fill a good part of the picture
        assert 0.08 < colormap_fraction(path, "viridis") < 0.9, path
    text = ws.format_summary(s)
    assert "q_z at psi = 0" in text and "det A = 0" in text


def test_cli_rejects_a_bad_grid_step(tmp_path):
    import argparse

    p = argparse.ArgumentParser()
    p.add_argument("--geometry")
    ws.add_arguments(p)
    with pytest.raises(ValueError, match="--step-mm"):
        ws.run(p.parse_args(["--step-mm", "0", "--out", str(tmp_path)]))
