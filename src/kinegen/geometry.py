"""Robot geometry: the TOML format, its loader and the loader's home-pose assembly check.

Lengths are millimetres. Angles are degrees in the file (keys ending ``_deg``) and
radians everywhere in Python. See ``docs/geometry.md`` and ``docs/conventions.md``.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import stat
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
# Words separated by single underscores: no "__" (reserved in C++, and the header is
# included from C++), no leading or trailing underscore.
_NAME_RE = re.compile(r"[a-z][a-z0-9]*(?:_[a-z0-9]+)*\Z")
NAME_MAX = 32  # characters: file names {name}_kinematics.* and C identifiers stay short
# The first word after the prefix of every identifier the generated C header declares
# (``{name}_bottom_ik``, ``{NAME}_OK``, ...; tests/test_c_symbols.py checks this list
# against the header and that the library defines no other external symbol). A name
# may not use one of these as a later word: then two valid names never give the same
# symbol (``a`` + ``bottom_ik`` and ``a_bottom`` + ``ik`` would), because ``n1_f1`` equal
# to ``n2_f2`` with n2 longer needs n2 = n1 + "_" + (the first words of f1).
RESERVED_WORDS = frozenset(
    "ambiguous bad bottom fail fk ik jacobian joint kinematics limit needle newton no ok parasitic "
    "real singular singularity status top transform unreachable wrong".split()
)
MAX_FILE_BYTES = 1 << 20  # a geometry file is ~1.5 kB; anything this large is not one
# Lengths: the geometry's scale (its longest rod) must lie in [SCALE_MIN, SCALE_MAX],
# and every length and coordinate within SCALE_MAX: the float build's constants and
# their squares then stay normal single-precision numbers (FLT_MAX ~ 3.4e38).
SCALE_MIN, SCALE_MAX = 1e-3, 1e9
LENGTH_RATIO_MIN = 1e-6  # every part length at least this fraction of the scale
# Home must be this far from every singularity and limit (relative measures, see
# _check_home_margins): 1e-3 is ~0.06 deg of a joint angle or 1e-3 of the scale.
HOME_MARGIN = 1e-3
_RAIL_WIDTH_RTOL = 1e-6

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

# The schema: key -> kind. Kinds: "name", "length" (positive, within SCALE_MAX),
# "coordinate" (within SCALE_MAX), "number", ("vec", n), ("points", n, m),
# ("lengths", n), ("ranges", n), "range", "angle90", "angle180".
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
        "p_x": "coordinate",
        "p_y": "coordinate",
        "phi_deg": "angle180",
        "q_z": "coordinate",
        "psi_x_deg": "angle180",
        "psi_y_deg": "angle180",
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
        try:
            v = float(x)
        except OverflowError:  # a TOML integer beyond float range
            raise self.fail(
                key, f"must be a finite number, got an integer of {len(str(x))} digits"
            ) from None
        if not math.isfinite(v):
            raise self.fail(key, f"must be a finite number, got {v!r}")
        return v

    def coordinate(self, x: Any, key: str) -> float:
        v = self.number(x, key)
        if abs(v) > SCALE_MAX:
            raise self.fail(
                key, f"{v!r} is beyond the length bound {SCALE_MAX:g} (single precision overflows)"
            )
        return v

    def length(self, x: Any, key: str) -> float:
        v = self.coordinate(x, key)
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

    def coords(self, x: Any, n: int, key: str) -> tuple[float, ...]:
        arr = self.array(x, n, key, "numbers")
        return tuple(self.coordinate(v, f"{key}[{i}]") for i, v in enumerate(arr))

    def range_(self, x: Any, key: str, coordinate: bool = False) -> Pair:
        lo, hi = (self.coords if coordinate else self.vec)(x, 2, key)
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

    def name(self, x: str, key: str) -> str:
        if len(x) > NAME_MAX:
            raise self.fail(key, f"must be at most {NAME_MAX} characters, got {len(x)}")
        if not _NAME_RE.match(x):
            raise self.fail(
                key,
                "must be lowercase words [a-z0-9] joined by single underscores, starting "
                f"with a letter (a C identifier prefix), got {x!r}",
            )
        reserved = [w for w in x.split("_")[1:] if w in RESERVED_WORDS]
        if reserved:
            raise self.fail(
                key,
                f"{x!r}: the word {reserved[0]!r} after the first is reserved (the generated "
                f"C symbols of two robots could collide: a + bottom_ik = a_bottom + ik)",
            )
        return x

    def value(self, x: Any, key: str, kind: Any) -> Any:
        if isinstance(kind, dict):
            return self.table(x, key, kind)
        if kind == "name":
            if not isinstance(x, str):
                raise self.fail(key, f"must be a string, got {_type_name(x)} {x!r}")
            return self.name(x, key)
        if kind == "length":
            return self.length(x, key)
        if kind == "number":
            return self.number(x, key)
        if kind == "coordinate":
            return self.coordinate(x, key)
        if kind == "range":
            return self.range_(x, key)
        if kind == "angle180":
            v = self.number(x, key)
            if not -180.0 < v < 180.0:
                raise self.fail(key, f"must be an angle in (-180, 180) degrees, got {v!r}")
            return v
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
            return tuple(self.coords(p, kind[2], f"{key}[{i}]") for i, p in enumerate(arr))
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
            return tuple(self.range_(r, f"{key}[{i}]", True) for i, r in enumerate(arr))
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
    _check_scale(geom)
    _check_home_assembly(geom)
    _check_home_margins(geom)
    return geom


def geometry_scale(g: Geometry) -> float:
    """The geometry's length scale: its longest rod (tolerances are relative to it)."""
    return max(g.bottom.rod_lengths)


def _check_scale(g: Geometry) -> None:
    scale = geometry_scale(g)
    if scale < SCALE_MIN:
        raise GeometryError(
            g.source,
            "bottom.rod_lengths",
            f"the longest rod, {scale!r}, is below the smallest supported scale {SCALE_MIN:g} "
            "(single precision underflows; use a smaller length unit)",
        )
    b, t = g.bottom, g.top
    parts = [(f"bottom.rod_lengths[{i}]", r) for i, r in enumerate(b.rod_lengths)]
    parts += [
        ("bottom.rail_width", b.rail_width),
        ("top.base_radius", t.base_radius),
        ("top.platform_radius", t.platform_radius),
        ("top.lower_link", t.lower_link),
        ("top.upper_link", t.upper_link),
        ("needle_length", g.needle_length),
    ]
    parts.append(("bottom.platform_joints", sum(math.hypot(*p) for p in b.platform_joints) / 3))
    for key, v in parts:
        if v < LENGTH_RATIO_MIN * scale:
            what = "the platform's mean joint radius" if key.endswith("joints") else "the length"
            raise GeometryError(
                g.source,
                key,
                f"{what} {v!r} is below {LENGTH_RATIO_MIN:g} of the geometry's scale "
                f"(the longest rod, {scale!r}): a degenerate robot",
            )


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
    except RecursionError:
        raise GeometryError(
            source, None, "invalid TOML: arrays or tables nested too deep"
        ) from None
    return geometry_from_dict(data, source, sha)


def _read_bounded(source: str) -> bytes:
    """The bytes of a regular file of at most MAX_FILE_BYTES (no FIFO, device or hang)."""
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused below.
        fd = os.open(source, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise GeometryError(source, None, "file not found") from None
    except OSError as exc:
        raise GeometryError(source, None, f"cannot read file: {exc.strerror or exc}") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = "a directory" if stat.S_ISDIR(mode) else "not a regular file"
            raise GeometryError(source, None, f"cannot read file: {kind}")
        chunks, size = [], 0
        while size <= MAX_FILE_BYTES:
            chunk = os.read(fd, MAX_FILE_BYTES + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        raw = b"".join(chunks)
    except OSError as exc:
        raise GeometryError(source, None, f"cannot read file: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if len(raw) > MAX_FILE_BYTES:
        raise GeometryError(
            source, None, f"larger than {MAX_FILE_BYTES} bytes: not a geometry file"
        )
    return raw


def load_geometry(path: str | os.PathLike) -> Geometry:
    """Read and validate a geometry TOML file (a regular file of at most 1 MiB)."""
    source = os.fspath(path)
    if isinstance(source, bytes):
        source = os.fsdecode(source)
    return _from_bytes(_read_bounded(source), source)


def geometry_or_default(path: str | os.PathLike | None) -> Geometry:
    """The geometry file at ``path``, or the packaged default where none is given."""
    return load_geometry(path) if path else default_geometry()


def default_geometry() -> Geometry:
    """The packaged default: the paper's Table I plus docs/conventions.md (paper_table1.toml)."""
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


def _check_home_margins(g: Geometry) -> None:
    """Home in the working mode, inside every limit, HOME_MARGIN away from singularity.

    Relative measures (docs/conventions.md's working mode rules and limits): per bottom leg
    |c_i . u| / |c_i| (0: the rod is perpendicular to its rail, a type I singularity);
    det A with its rows divided by |c_i| and its phi column by |b| (type II); each B_i
    inside the rails by HOME_MARGIN x scale; per top leg sin(theta_i1 - theta_i2) (0: a
    stretched or folded leg) and the S joint's height above its knee over the link
    length; the tilt, active angles and strokes inside their limits by the margin.
    """
    src, b, t, m = g.source, g.bottom, g.top, HOME_MARGIN
    scale = geometry_scale(g)
    px, py, phi = g.home[:3]
    c, s = math.cos(phi), math.sin(phi)
    u = b.rail_direction
    rows = []
    for i, ((wu, disc), rho) in enumerate(zip(_bottom_home_legs(g), b.rod_lengths, strict=True)):
        d = wu - b.rod_sides[i] * math.sqrt(max(disc, 0.0))
        lo, hi = b.stroke[i]
        if not lo + m * scale <= d <= hi - m * scale:
            raise GeometryError(
                src,
                f"bottom.stroke[{i}]",
                f"leg {i + 1}: the home slider displacement {d:.6g} is within "
                f"{m:g} x scale of the stroke's end [{lo}, {hi}]",
            )
        along = math.sqrt(max(disc, 0.0)) / rho
        if along < m:
            raise GeometryError(
                src,
                f"bottom.rod_lengths[{i}]",
                f"leg {i + 1}: the rod is perpendicular to its rail at home (type I "
                f"singularity: |c.u|/|c| = {along:.3g} < {m:g})",
            )
        bx, by = b.platform_joints[i]
        rb = (c * bx - s * by, s * bx + c * by)
        ax, ay = b.slider_reference[i]
        joint = (px + rb[0], py + rb[1])
        ci = (joint[0] - ax - d * u[0], joint[1] - ay - d * u[1])
        rows.append((ci[0] / rho, ci[1] / rho, _cross(rb, ci) / rho))
        offset, rails = _cross(joint, u), [_cross(a, u) for a in b.slider_reference]
        if not min(rails) + m * scale < offset < max(rails) - m * scale:
            raise GeometryError(
                src,
                "home",
                f"leg {i + 1}: the platform joint B_{i + 1} is not inside the rails at home "
                "(docs/conventions.md working mode rule 3)",
            )
    b_mean = sum(math.hypot(*p) for p in b.platform_joints) / 3
    (a11, a12, a13), (a21, a22, a23), (a31, a32, a33) = rows
    det = (
        a11 * (a22 * a33 - a23 * a32)
        - a12 * (a21 * a33 - a23 * a31)
        + a13 * (a21 * a32 - a22 * a31)
    ) / b_mean
    if not abs(det) >= m:
        raise GeometryError(
            src,
            "home",
            f"the bottom module is singular at home (type II: relative det A = {det:.3g}, "
            f"needs |det| >= {m:g})",
        )
    psi_z, tilt, _ = _top_home_rotation(g.home[4], g.home[5])
    if not math.cos(g.home[4]) + math.cos(g.home[5]) > m:
        raise GeometryError(src, "home", "cos psi_x + cos psi_y must be > 0 (top rule 3)")
    if not tilt <= t.tilt_limit - m:
        raise GeometryError(
            src,
            "top.tilt_limit_deg",
            f"the home tilt {math.degrees(tilt):.4f} deg is not inside the tilt limit "
            f"{math.degrees(t.tilt_limit):g} deg",
        )
    lo, hi = t.active_angle
    l1, l2 = t.lower_link, t.upper_link
    for i, (rho, h) in enumerate(_top_home_legs(g)):
        theta = _active_angle(l1, l2, rho, h)
        if theta is None:
            continue  # reported by _check_home_assembly
        if not lo + m <= theta <= hi - m:
            raise GeometryError(
                src,
                "top.active_angle_deg",
                f"top leg {i + 1}: the home active angle {math.degrees(theta):.4f} deg is "
                f"within {m:g} rad of the limit [{math.degrees(lo):g}, {math.degrees(hi):g}] deg",
            )
        knee = (l1 * math.cos(theta), -l1 * math.sin(theta))
        theta2 = math.atan2(-(h - knee[1]), rho - knee[0])
        if not math.sin(theta - theta2) >= m:
            raise GeometryError(
                src,
                "home",
                f"top leg {i + 1}: the knee is not bent outward at home (type I singularity: "
                f"sin(theta_{i + 1}1 - theta_{i + 1}2) = {math.sin(theta - theta2):.3g} < {m:g})",
            )
        if not (h - knee[1]) / l2 >= m or not g.home[3] > 0.0:
            raise GeometryError(
                src,
                "home",
                f"top leg {i + 1}: the S joint is not above its knee and the base at home "
                "(docs/conventions.md top rule 2)",
            )
    del psi_z


def home_actuators(
    geometry: Geometry, sides: tuple[int, int, int] | None = None
) -> tuple[float, float, float, float, float, float]:
    """Actuator values at the home pose: (d_1, d_2, d_3, theta_11, theta_21, theta_31).

    ``sides[i]`` picks the bottom root: the one with sign((B_i - s_i) . u) == sides[i]
    (docs/conventions.md's home sides, (+1, -1, +1) for the default geometry). theta_i1 is in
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
