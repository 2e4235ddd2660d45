"""Robot geometry: the TOML format, its loader and the loader's home-pose assembly check.

Lengths are millimetres. Angles are degrees in the file (keys ending ``_deg``) and
radians everywhere in Python. See ``docs/geometry.md`` and ``/work/shared/ROBOT.md``.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import tomllib
from dataclasses import dataclass
from importlib import resources
from typing import Any

__all__ = [
    "BottomGeometry",
    "Geometry",
    "GeometryError",
    "TopGeometry",
    "default_geometry",
    "geometry_from_dict",
    "home_actuators",
    "load_geometry",
]

DEFAULT_SOURCE = "<default: paper_table1>"
_DEFAULT_RESOURCE = "data/paper_table1.toml"
_NAME_RE = re.compile(r"[a-z][a-z0-9_]*\Z")
_RAIL_WIDTH_RTOL = 1e-6
# ROBOT.md: sign((B_i - s_i) . u) at home for the default geometry, legs 1, 2, 3.
DEFAULT_HOME_SIDES = (1, -1, 1)

Pair = tuple[float, float]
Triple = tuple[float, float, float]


class GeometryError(ValueError):
    """A geometry file is missing, malformed or describes an impossible robot.

    ``str(err)`` is ``"<file>: <dotted.key>: <problem>"`` (no key part when the problem
    concerns the whole file, e.g. a TOML syntax error). The parts are kept as the
    attributes ``source``, ``key`` and ``problem``.
    """

    def __init__(self, source: str, key: str | None, problem: str):
        self.source = source
        self.key = key
        self.problem = problem
        msg = f"{source}: {key}: {problem}" if key else f"{source}: {problem}"
        super().__init__(msg)

    def __reduce__(self):  # keep pickling (e.g. multiprocessing) working
        return (type(self), (self.source, self.key, self.problem))


@dataclass(frozen=True)
class BottomGeometry:
    rail_direction: Pair  # unit vector u
    rail_width: float
    slider_reference: tuple[Pair, Pair, Pair]  # a_i in {s}
    platform_joints: tuple[Pair, Pair, Pair]  # b_i in {b}
    rod_lengths: Triple
    stroke: tuple[Pair, Pair, Pair]  # (min, max) of d_i
    rod_sides: tuple[int, int, int]  # sign((B_i - s_i) . u) in the working mode


@dataclass(frozen=True)
class TopGeometry:
    base_radius: float
    platform_radius: float
    lower_link: float
    upper_link: float
    active_angle: Pair  # (min, max) of theta_i1, radians
    s_joint_cone: float  # radians
    tilt_limit: float  # radians


@dataclass(frozen=True)
class Geometry:
    name: str
    needle_length: float
    bottom: BottomGeometry
    top: TopGeometry
    home: tuple[float, float, float, float, float, float]  # p_x, p_y, phi, q_z, psi_x, psi_y
    source: str  # path of the file it came from, or "<default: paper_table1>"
    sha256: str  # hex sha256 of the file's bytes

    def numeric_values(self) -> dict[str, float]:
        """Flat dict of the geometry's numbers, keyed by the SymPy symbol names."""
        b, t = self.bottom, self.top
        out: dict[str, float] = {"u_x": b.rail_direction[0], "u_y": b.rail_direction[1]}
        for i in range(3):
            out[f"a{i + 1}_x"], out[f"a{i + 1}_y"] = b.slider_reference[i]
        for i in range(3):
            out[f"b{i + 1}_x"], out[f"b{i + 1}_y"] = b.platform_joints[i]
        for i in range(3):
            out[f"rho_{i + 1}"] = b.rod_lengths[i]
        out.update(
            r_b=t.base_radius,
            r_c=t.platform_radius,
            l_1=t.lower_link,
            l_2=t.upper_link,
            needle_length=self.needle_length,
        )
        return {k: float(v) for k, v in out.items()}


# --------------------------------------------------------------------------- parsing

# The schema: key -> kind. Kinds: "name", "length" (positive number), "number",
# ("vec", n), ("points", n, m), ("lengths", n), ("ranges", n), "range", "angle90".
_TOP_LEVEL = {"name": "name", "needle_length": "length"}
_TABLES = {
    "bottom": {
        "rail_direction": ("vec", 2),
        "rail_width": "length",
        "slider_reference": ("points", 3, 2),
        "platform_joints": ("points", 3, 2),
        "rod_lengths": ("lengths", 3),
        "stroke": ("ranges", 3),
        "rod_sides": ("sides", 3),
    },
    "top": {
        "base_radius": "length",
        "platform_radius": "length",
        "lower_link": "length",
        "upper_link": "length",
        "active_angle_deg": "range",
        "s_joint_cone_deg": "angle90",
        "tilt_limit_deg": "angle90",
    },
    "home": {
        "p_x": "number",
        "p_y": "number",
        "phi_deg": "number",
        "q_z": "number",
        "psi_x_deg": "number",
        "psi_y_deg": "number",
    },
}


def _type_name(x: Any) -> str:
    return {bool: "a boolean", str: "a string", list: "an array", dict: "a table"}.get(
        type(x), type(x).__name__
    )


class _Reader:
    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str | None, problem: str) -> GeometryError:
        return GeometryError(self.source, key, problem)

    def number(self, x: Any, key: str) -> float:
        # bool is a subclass of int: reject it explicitly.
        if isinstance(x, bool) or not isinstance(x, int | float):
            raise self.fail(key, f"must be a number, got {_type_name(x)} {x!r}")
        v = float(x)
        if not math.isfinite(v):
            raise self.fail(key, f"must be a finite number, got {v!r}")
        return v

    def length(self, x: Any, key: str) -> float:
        v = self.number(x, key)
        if v <= 0.0:
            raise self.fail(key, f"must be a positive length, got {v!r}")
        return v

    def array(self, x: Any, n: int, key: str, what: str) -> list:
        if not isinstance(x, list):
            raise self.fail(key, f"must be an array of {n} {what}, got {_type_name(x)} {x!r}")
        if len(x) != n:
            raise self.fail(key, f"must be an array of {n} {what}, got {len(x)} entries")
        return x

    def vec(self, x: Any, n: int, key: str) -> tuple[float, ...]:
        arr = self.array(x, n, key, "numbers")
        return tuple(self.number(v, f"{key}[{i}]") for i, v in enumerate(arr))

    def range_(self, x: Any, key: str) -> Pair:
        lo, hi = self.vec(x, 2, key)
        if not lo < hi:
            raise self.fail(key, f"must be a range [min, max] with min < max, got [{lo}, {hi}]")
        return (lo, hi)

    def table(self, x: Any, key: str, schema: dict[str, Any]) -> dict[str, Any]:
        if not isinstance(x, dict):
            raise self.fail(key, f"must be a table, got {_type_name(x)} {x!r}")
        prefix = f"{key}." if key else ""
        for k in x:
            if k not in schema:
                expected = ", ".join(schema)
                raise self.fail(f"{prefix}{k}", f"unknown key (expected one of: {expected})")
        for k in schema:
            if k not in x:
                raise self.fail(f"{prefix}{k}", "missing key")
        return {k: self.value(x[k], f"{prefix}{k}", kind) for k, kind in schema.items()}

    def value(self, x: Any, key: str, kind: Any) -> Any:
        if isinstance(kind, dict):
            return self.table(x, key, kind)
        if kind == "name":
            if not isinstance(x, str):
                raise self.fail(key, f"must be a string, got {_type_name(x)} {x!r}")
            if not _NAME_RE.match(x):
                raise self.fail(key, f"must be a C identifier matching [a-z][a-z0-9_]*, got {x!r}")
            return x
        if kind == "length":
            return self.length(x, key)
        if kind == "number":
            return self.number(x, key)
        if kind == "range":
            return self.range_(x, key)
        if kind == "angle90":
            v = self.number(x, key)
            if not 0.0 < v < 90.0:
                raise self.fail(key, f"must be an angle in (0, 90) degrees, got {v!r}")
            return v
        tag = kind[0]
        if tag == "vec":
            return self.vec(x, kind[1], key)
        if tag == "points":
            arr = self.array(x, kind[1], key, "[x, y] points")
            return tuple(self.vec(p, kind[2], f"{key}[{i}]") for i, p in enumerate(arr))
        if tag == "lengths":
            arr = self.array(x, kind[1], key, "lengths")
            return tuple(self.length(v, f"{key}[{i}]") for i, v in enumerate(arr))
        if tag == "sides":
            arr = self.array(x, kind[1], key, "signs (+1 or -1)")
            for i, v in enumerate(arr):
                if isinstance(v, bool) or v not in (1, -1):
                    raise self.fail(f"{key}[{i}]", f"must be +1 or -1, got {v!r}")
            return tuple(int(v) for v in arr)
        if tag == "ranges":
            arr = self.array(x, kind[1], key, "[min, max] ranges")
            return tuple(self.range_(r, f"{key}[{i}]") for i, r in enumerate(arr))
        raise AssertionError(kind)  # pragma: no cover


def geometry_from_dict(data: dict, source: str, sha256: str) -> Geometry:
    """Validate a parsed TOML document and build a :class:`Geometry`.

    Raises :class:`GeometryError` naming ``source``, the dotted key and the problem.
    """
    rd = _Reader(source)
    v = rd.table(data, "", {**_TOP_LEVEL, **_TABLES})
    b, t, h = v["bottom"], v["top"], v["home"]

    ux, uy = b["rail_direction"]
    norm = math.hypot(ux, uy)
    if norm == 0.0:
        raise rd.fail("bottom.rail_direction", "must be a nonzero vector, got [0, 0]")
    u = (ux / norm, uy / norm)

    # Rail lines: the lines through each a_i along u. Their signed offsets across u.
    offsets = [_cross(a, u) for a in b["slider_reference"]]
    spread = max(offsets) - min(offsets)
    L = b["rail_width"]
    if abs(spread - L) > _RAIL_WIDTH_RTOL * L:
        raise rd.fail(
            "bottom.rail_width",
            f"is {L!r} but the rail lines through bottom.slider_reference are "
            f"{spread!r} apart (perpendicular to bottom.rail_direction)",
        )

    bottom = BottomGeometry(
        rail_direction=u,
        rail_width=L,
        slider_reference=b["slider_reference"],
        platform_joints=b["platform_joints"],
        rod_lengths=b["rod_lengths"],
        stroke=b["stroke"],
        rod_sides=b["rod_sides"],
    )
    top = TopGeometry(
        base_radius=t["base_radius"],
        platform_radius=t["platform_radius"],
        lower_link=t["lower_link"],
        upper_link=t["upper_link"],
        active_angle=tuple(math.radians(a) for a in t["active_angle_deg"]),
        s_joint_cone=math.radians(t["s_joint_cone_deg"]),
        tilt_limit=math.radians(t["tilt_limit_deg"]),
    )
    home = (
        h["p_x"],
        h["p_y"],
        math.radians(h["phi_deg"]),
        h["q_z"],
        math.radians(h["psi_x_deg"]),
        math.radians(h["psi_y_deg"]),
    )
    geom = Geometry(
        name=v["name"],
        needle_length=v["needle_length"],
        bottom=bottom,
        top=top,
        home=home,
        source=source,
        sha256=sha256,
    )
    _check_home_assembly(geom)
    return geom


def _from_bytes(raw: bytes, source: str) -> Geometry:
    sha = hashlib.sha256(raw).hexdigest()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise GeometryError(source, None, f"not valid UTF-8: {exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:  # message carries "(at line L, column C)"
        raise GeometryError(source, None, f"invalid TOML: {exc}") from None
    return geometry_from_dict(data, source, sha)


def load_geometry(path: str | os.PathLike) -> Geometry:
    """Read and validate a geometry TOML file."""
    source = os.fspath(path)
    try:
        with open(source, "rb") as f:
            raw = f.read()
    except FileNotFoundError:
        raise GeometryError(source, None, "file not found") from None
    except OSError as exc:
        raise GeometryError(source, None, f"cannot read file: {exc.strerror or exc}") from None
    return _from_bytes(raw, source)


def default_geometry() -> Geometry:
    """The packaged default: the paper's Table I plus ROBOT.md (``paper_table1.toml``)."""
    raw = resources.files("kinegen").joinpath(_DEFAULT_RESOURCE).read_bytes()
    return _from_bytes(raw, DEFAULT_SOURCE)


# --------------------------------------------------------------------------- home check


def _cross(a: Pair, b: Pair) -> float:
    return a[0] * b[1] - a[1] * b[0]


def _bottom_home_legs(g: Geometry) -> list[tuple[float, float]]:
    """Per leg, (w.u, disc) at home; d_i = w.u - sigma_i sqrt(disc), w = B_i - a_i."""
    b = g.bottom
    px, py, phi = g.home[0], g.home[1], g.home[2]
    c, s = math.cos(phi), math.sin(phi)
    u = b.rail_direction
    legs = []
    for (ax, ay), (bx, by), rho in zip(
        b.slider_reference, b.platform_joints, b.rod_lengths, strict=True
    ):
        w = (px + c * bx - s * by - ax, py + s * bx + c * by - ay)
        legs.append((w[0] * u[0] + w[1] * u[1], rho * rho - _cross(w, u) ** 2))
    return legs


def _top_home_rotation(psi_x: float, psi_y: float) -> tuple[float, float, list[list[float]]]:
    """(psi_z, tilt, R_bc) for R_bc = Rx(psi_x) Ry(psi_y) Rz(psi_z), psi_z from Eq. 15."""
    cx, sx, cy, sy = math.cos(psi_x), math.sin(psi_x), math.cos(psi_y), math.sin(psi_y)
    psi_z = math.atan2(-sx * sy, cx + cy)
    cz, sz = math.cos(psi_z), math.sin(psi_z)
    R = [
        [cy * cz, -cy * sz, sy],
        [sx * sy * cz + cx * sz, -sx * sy * sz + cx * cz, -sx * cy],
        [-cx * sy * cz + sx * sz, cx * sy * sz + sx * cz, cx * cy],
    ]
    return psi_z, math.acos(max(-1.0, min(1.0, R[2][2]))), R


def _top_home_legs(g: Geometry) -> list[tuple[float, float]]:
    """Per leg, (rho, h): the S joint's radial offset from the base joint, and height."""
    t = g.top
    q_z, psi_x, psi_y = g.home[3], g.home[4], g.home[5]
    _, _, R = _top_home_rotation(psi_x, psi_y)
    rc = t.platform_radius
    q = ((rc / 2.0) * (R[0][0] - R[1][1]), -rc * R[1][0], q_z)
    legs = []
    for i in range(3):
        a = 2.0 * math.pi * i / 3.0
        ca, sa = math.cos(a), math.sin(a)
        o3 = [q[k] + R[k][0] * rc * ca + R[k][1] * rc * sa for k in range(3)]
        legs.append((o3[0] * ca + o3[1] * sa - t.base_radius, o3[2]))
    return legs


def _active_angle(l1: float, l2: float, rho: float, h: float) -> float | None:
    """theta_i1 (paper's sign, knee outward), or None if the leg cannot reach."""
    n = math.hypot(rho, h)
    if n == 0.0 or not abs(l1 - l2) <= n <= l1 + l2:
        return None
    cos_arg = (l1 * l1 + n * n - l2 * l2) / (2.0 * l1 * n)
    return math.acos(max(-1.0, min(1.0, cos_arg))) - math.atan2(h, rho)


def _check_home_assembly(g: Geometry) -> None:
    src = g.source
    for i, ((wu, disc), (lo, hi)) in enumerate(
        zip(_bottom_home_legs(g), g.bottom.stroke, strict=True)
    ):
        if disc < 0.0:
            raise GeometryError(
                src,
                "home",
                f"leg {i + 1} cannot reach its rail at the home pose "
                f"(rod {g.bottom.rod_lengths[i]!r} is shorter than the joint's distance "
                f"from the rail line, {math.sqrt(g.bottom.rod_lengths[i] ** 2 - disc)!r})",
            )
        d_home = wu - g.bottom.rod_sides[i] * math.sqrt(disc)
        if not lo <= d_home <= hi:
            raise GeometryError(
                src,
                f"bottom.stroke[{i}]",
                f"leg {i + 1}: the home slider displacement {d_home:.4f} (on the side "
                f"bottom.rod_sides[{i}] = {g.bottom.rod_sides[i]:+d}) lies outside the "
                f"stroke [{lo}, {hi}]",
            )
    t = g.top
    lo, hi = t.active_angle
    for i, (rho, h) in enumerate(_top_home_legs(g)):
        theta = _active_angle(t.lower_link, t.upper_link, rho, h)
        if theta is None:
            raise GeometryError(
                src,
                "home",
                f"top leg {i + 1} cannot reach its spherical joint at the home "
                f"pose (distance {math.hypot(rho, h):.4f}, links {t.lower_link!r} + "
                f"{t.upper_link!r})",
            )
        if not lo <= theta <= hi:
            raise GeometryError(
                src,
                "top.active_angle_deg",
                f"top leg {i + 1}: home active angle "
                f"theta_{i + 1}1 = {math.degrees(theta):.4f} deg is outside the limit "
                f"[{math.degrees(lo):g}, {math.degrees(hi):g}] deg",
            )


def home_actuators(
    geometry: Geometry, sides: tuple[int, int, int] | None = None
) -> tuple[float, float, float, float, float, float]:
    """Actuator values at the home pose: (d_1, d_2, d_3, theta_11, theta_21, theta_31).

    ``sides[i]`` picks the bottom root: the one with sign((B_i - s_i) . u) == sides[i]
    (ROBOT.md's home sides, (+1, -1, +1) for the default geometry). theta_i1 is in
    radians with the paper's sign (knee outward). Uses the loader's own home math.
    """
    sides = geometry.bottom.rod_sides if sides is None else sides
    if len(sides) != 3 or any(s not in (1, -1) for s in sides):
        raise ValueError(f"sides must be three of +1/-1, got {sides!r}")
    ds = []
    for i, ((wu, disc), sigma) in enumerate(zip(_bottom_home_legs(geometry), sides, strict=True)):
        if disc < 0.0:
            raise GeometryError(
                geometry.source, "home", f"leg {i + 1} cannot reach its rail at the home pose"
            )
        ds.append(wu - sigma * math.sqrt(disc))
    t = geometry.top
    thetas = []
    for i, (rho, h) in enumerate(_top_home_legs(geometry)):
        theta = _active_angle(t.lower_link, t.upper_link, rho, h)
        if theta is None:
            raise GeometryError(
                geometry.source,
                "home",
                f"top leg {i + 1} cannot reach its spherical joint at the home pose",
            )
        thetas.append(theta)
    return (ds[0], ds[1], ds[2], thetas[0], thetas[1], thetas[2])
