"""Measurement CSV files and the calibrated geometry file."""

from __future__ import annotations

import csv
import math
import tomllib

import numpy as np

from .model import CalibrationError

ACTUATOR_COLUMNS = ("d_1", "d_2", "d_3", "theta_11", "theta_21", "theta_31")
TIP_COLUMNS = ("x", "y", "z")
AXIS_COLUMNS = ("ax", "ay", "az")
POSE_COLUMNS = ("p_x", "p_y", "phi", "q_z", "psi_x", "psi_y")
AXIS_TOL = 1e-3


def read_measurements(path):
    """(q (N, 6), tip (N, 3), axis (N, 3) or None) from a measurement CSV.

    Header required; columns by name, in any order; other columns (e.g. the pose of a
    suggested-poses file) are ignored. Raises CalibrationError naming the file, row
    (1 = first data row) and column.
    """
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: measurement file not found") from None
    except UnicodeDecodeError as exc:
        raise CalibrationError(f"{path}: not UTF-8 CSV text: {exc}") from None
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        raise CalibrationError(f"{path}: empty file (a header and one row per pose expected)")
    header = [c.strip() for c in rows[0]]
    missing = [c for c in ACTUATOR_COLUMNS + TIP_COLUMNS if c not in header]
    if missing:
        raise CalibrationError(f"{path}: header: missing column(s) {', '.join(missing)}")
    has_axis = [c in header for c in AXIS_COLUMNS]
    if any(has_axis) and not all(has_axis):
        raise CalibrationError(f"{path}: header: the axis needs all of ax, ay, az")
    cols = list(ACTUATOR_COLUMNS + TIP_COLUMNS + (AXIS_COLUMNS if all(has_axis) else ()))
    index = [header.index(c) for c in cols]
    data = np.zeros((len(rows) - 1, len(cols)))
    for r, row in enumerate(rows[1:], start=1):
        if len(row) != len(header):
            raise CalibrationError(
                f"{path}: row {r}: {len(row)} fields, the header has {len(header)}"
            )
        for k, (c, i) in enumerate(zip(cols, index, strict=True)):
            try:
                v = float(row[i])
            except ValueError:
                raise CalibrationError(
                    f"{path}: row {r}, column {c}: not a number: {row[i]!r}"
                ) from None
            if not math.isfinite(v):
                raise CalibrationError(f"{path}: row {r}, column {c}: must be finite, got {v}")
            data[r - 1, k] = v
    if len(data) == 0:
        raise CalibrationError(f"{path}: no data rows")
    axis = None
    if all(has_axis):
        axis = data[:, 9:12]
        norm = np.linalg.norm(axis, axis=1)
        bad = np.flatnonzero(np.abs(norm - 1.0) > AXIS_TOL)
        if bad.size:
            raise CalibrationError(
                f"{path}: row {bad[0] + 1}: the axis (ax, ay, az) must be a unit vector, "
                f"its norm is {norm[bad[0]]:.6f}"
            )
        axis = axis / norm[:, None]
    return data[:, :6], data[:, 6:9], axis


def write_measurements(path, q, tip, axis=None, pose=None):
    """The CSV format read_measurements reads (pose columns optional, ignored on read)."""
    header = list(ACTUATOR_COLUMNS)
    cols = [np.asarray(q)]
    if tip is not None:
        header += TIP_COLUMNS
        cols.append(np.asarray(tip))
    if axis is not None:
        header += AXIS_COLUMNS
        cols.append(np.asarray(axis))
    if pose is not None:
        header += POSE_COLUMNS
        cols.append(np.asarray(pose))
    data = np.concatenate(cols, axis=1)
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(header)
        for row in data:
            w.writerow([repr(float(v)) for v in row])


def _num(v):
    return repr(float(v))


def _deg(rad):
    """A limit in degrees as the file had it (radians -> degrees loses the last digit)."""
    return repr(float(f"{math.degrees(rad):.12g}"))


def _legs(values, fmt, scalar=True):
    """One value where the three legs agree (and ``scalar``), else an array of three."""
    texts = [fmt(v) for v in values]
    return texts[0] if scalar and len(set(texts)) == 1 else f"[{', '.join(texts)}]"


def _pair(p):
    return f"[{_num(p[0])}, {_num(p[1])}]"


def geometry_text(geometry, symbols, name, comments=()):
    """TOML text of a geometry with the calibrated per-leg symbol values ``symbols``.

    The slider zero offsets z_i are written into slider_reference along the rail
    (s_i = a_i + (d_i + z_i) u_i = (a_i + z_i u_i) + d_i u_i). The rail directions (one
    where the sliders agree), the top's radii, links, angles and encoder zeros are
    written per leg (one value where the legs agree).
    """
    b, t, h = geometry.bottom, geometry.top, geometry.home
    dirs = [(math.cos(symbols[f"gamma_{i}"]), math.sin(symbols[f"gamma_{i}"])) for i in (1, 2, 3)]
    a = [
        (
            symbols[f"a{i}_x"] + symbols[f"z_{i}"] * u[0],
            symbols[f"a{i}_y"] + symbols[f"z_{i}"] * u[1],
        )
        for i, u in zip((1, 2, 3), dirs, strict=True)
    ]
    bj = [(symbols[f"b{i}_x"], symbols[f"b{i}_y"]) for i in (1, 2, 3)]
    rho = [symbols[f"rho_{i}"] for i in (1, 2, 3)]
    # the rail width across the rails' mean direction, as the loader checks it
    mx, my = sum(u[0] for u in dirs), sum(u[1] for u in dirs)
    u = (mx / math.hypot(mx, my), my / math.hypot(mx, my))
    offsets = [p[0] * u[1] - p[1] * u[0] for p in a]
    width = max(offsets) - min(offsets)
    lines = [f"# {c}" for c in comments]
    lines += [
        f'name = "{name}"',
        f"needle_length = {_num(symbols['needle_length'])}",
        "",
        "[bottom]",
        f"rail_direction = {_legs(dirs, _pair)}",
        f"rail_width = {_num(width)}",
        f"slider_reference = [{', '.join(_pair(p) for p in a)}]",
        f"platform_joints = [{', '.join(_pair(p) for p in bj)}]",
        f"rod_lengths = [{', '.join(_num(r) for r in rho)}]",
        f"stroke = [{', '.join(_pair(s) for s in b.stroke)}]",
        f"rod_sides = [{', '.join(str(s) for s in b.rod_sides)}]",
        "",
        "[top]",
        f"base_radius = {_legs([symbols[f'r_b{i}'] for i in (1, 2, 3)], _num)}",
        f"platform_radius = {_legs([symbols[f'r_c{i}'] for i in (1, 2, 3)], _num)}",
        f"lower_link = {_legs([symbols[f'l_1{i}'] for i in (1, 2, 3)], _num)}",
        f"upper_link = {_legs([symbols[f'l_2{i}'] for i in (1, 2, 3)], _num)}",
        f"base_angle_deg = {_legs([symbols[f'alpha_{i}'] for i in (1, 2, 3)], _deg, False)}",
        f"platform_angle_deg = {_legs([symbols[f'beta_{i}'] for i in (1, 2, 3)], _deg, False)}",
        f"active_angle_zero_deg = {_legs([symbols[f'o_{i}'] for i in (1, 2, 3)], _deg)}",
        f"active_angle_deg = [{_deg(t.active_angle[0])}, {_deg(t.active_angle[1])}]",
    ]
    lines += [
        f"{key} = {_deg(v)}"
        for key, v in (("s_joint_cone_deg", t.s_joint_cone), ("tilt_limit_deg", t.tilt_limit))
        if v is not None  # an omitted limit stays omitted
    ]
    lines += [
        "",
        "[home]",
        f"p_x = {_num(h[0])}",
        f"p_y = {_num(h[1])}",
        f"phi_deg = {_deg(h[2])}",
        f"q_z = {_num(h[3])}",
        f"psi_x_deg = {_deg(h[4])}",
        f"psi_y_deg = {_deg(h[5])}",
        "",
    ]
    text = "\n".join(lines)
    tomllib.loads(text)  # our own output must parse
    return text
