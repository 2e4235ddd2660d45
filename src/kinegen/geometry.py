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
# Per-slider rail directions may differ by this much from their mean (a built robot's
# rails are parallel to a fraction of a degree): beyond it "between the rails" (rule 3)
# and the rail width lose their meaning.
_RAIL_SPREAD_MAX = math.radians(10.0)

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
    rail_direction: Pair  # unit vector: the rails' mean direction (rail_width, pictures)
    rail_width: float
    slider_reference: tuple[Pair, Pair, Pair]  # a_i in {s}
    platform_joints: tuple[Pair, Pair, Pair]  # b_i in {b}
    rod_lengths: Triple
    stroke: tuple[Pair, Pair, Pair]  # (min, max) of d_i
    rod_sides: tuple[int, int, int]  # sign((B_i - s_i) . u) in the working mode
    # The file's slider_zero z_i (d_i = reading + z_i): already folded into
    # slider_reference above (a_i + z_i u_i), which is all the kinematics need.
    slider_zero: Triple = (0.0, 0.0, 0.0)
    # u_i, the unit direction of slider i's rail (a built robot's rails differ a little);
    # None: every slider moves along rail_direction.
    rail_directions: tuple[Pair, Pair, Pair] | None = None

    @property
    def directions(self) -> tuple[Pair, Pair, Pair]:
        """u_i per slider."""
        u = self.rail_direction
        return self.rail_directions or (u, u, u)

    def rail_margins(self, joint: Pair) -> tuple[float, float]:
        """docs/conventions.md rule 3: how far ``joint`` lies inside the line of slider 1
        (through a_1 along u_1) and inside that of slider 2, toward the other rail [mm];
        both must be positive."""
        lines = zip(self.slider_reference[:2], self.directions[:2], rail_sides(self), strict=True)
        return tuple(  # type: ignore[return-value]
            side * (_cross(joint, u) - _cross(a, u)) for a, u, side in lines
        )


@dataclass(frozen=True)
class TopGeometry:
    """Per leg i (docs/geometry.md): the base joint r_b,i e_i at base angle alpha_i, the
    links l_1,i and l_2,i, the platform joint c_i = r_c,i (cos beta_i, sin beta_i, 0) in
    {c}, and the encoder zero o_i (theta_i1 = reading + o_i). Angles in degrees as the
    file gives them (exact in the derivation); the radians are properties."""

    base_radius: Triple  # r_b,i
    platform_radius: Triple  # r_c,i
    lower_link: Triple  # l_1,i
    upper_link: Triple  # l_2,i
    active_angle: Pair  # (min, max) of the reading theta_i1, radians
    s_joint_cone: float | None  # radians; None: not enforced
    tilt_limit: float | None  # radians; None: not enforced
    base_angle_deg: Triple = (0.0, 120.0, 240.0)  # alpha_i
    platform_angle_deg: Triple = (0.0, 120.0, 240.0)  # beta_i
    active_angle_zero_deg: Triple = (0.0, 0.0, 0.0)  # o_i

    @property
    def base_angle(self) -> Triple:
        return _radians3(self.base_angle_deg)

    @property
    def platform_angle(self) -> Triple:
        return _radians3(self.platform_angle_deg)

    @property
    def active_angle_zero(self) -> Triple:
        return _radians3(self.active_angle_zero_deg)

    @property
    def symmetric(self) -> bool:
        """All legs alike at 0, 120, 240 deg: the paper's design (its closed forms hold)."""
        alike = all(len(set(v)) == 1 for v in (self.base_radius, self.platform_radius))
        alike &= all(len(set(v)) == 1 for v in (self.lower_link, self.upper_link))
        sym = (0.0, 120.0, 240.0)
        return (
            alike
            and self.base_angle_deg == sym
            and self.platform_angle_deg == sym
            and (self.active_angle_zero_deg == (0.0, 0.0, 0.0))
        )


def _radians3(v: Triple) -> Triple:
    return (math.radians(v[0]), math.radians(v[1]), math.radians(v[2]))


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
        out: dict[str, float] = {}
        for i, u in enumerate(b.directions):
            out[f"u{i + 1}_x"], out[f"u{i + 1}_y"] = u
        for i in range(3):
            out[f"a{i + 1}_x"], out[f"a{i + 1}_y"] = b.slider_reference[i]
        for i in range(3):
            out[f"b{i + 1}_x"], out[f"b{i + 1}_y"] = b.platform_joints[i]
        for i in range(3):
            out[f"rho_{i + 1}"] = b.rod_lengths[i]
        for i in range(3):  # derivation/symbols.py's per-leg top symbols
            k = i + 1
            out[f"r_b{k}"], out[f"r_c{k}"] = t.base_radius[i], t.platform_radius[i]
            out[f"l_1{k}"], out[f"l_2{k}"] = t.lower_link[i], t.upper_link[i]
            out[f"alpha_deg_{k}"] = t.base_angle_deg[i]
            out[f"beta_deg_{k}"] = t.platform_angle_deg[i]
            out[f"o_deg_{k}"] = t.active_angle_zero_deg[i]
        out["plane_sign"] = _leg_plane_weights(t)[2]
        out["needle_length"] = self.needle_length
        return {k: float(v) for k, v in out.items()}


# --------------------------------------------------------------------------- parsing

# The schema: key -> kind. Kinds: "name", "length" (positive, within SCALE_MAX),
# "coordinate" (within SCALE_MAX), "number", ("vec", n), ("points", n, m),
# ("lengths", n), ("ranges", n), "range", "angle90", "angle180".
_TOP_LEVEL = {"name": "name", "needle_length": "length"}
_TABLES = {
    "bottom": {
        "rail_direction": ("per_leg_vec", 2),
        "rail_width": "length",
        "slider_reference": ("points", 3, 2),
        "platform_joints": ("points", 3, 2),
        "rod_lengths": ("lengths", 3),
        "stroke": ("ranges", 3),
        "rod_sides": ("sides", 3),
        "slider_zero": ("per_leg", "coordinate"),
    },
    "top": {
        "base_radius": ("per_leg", "length"),
        "platform_radius": ("per_leg", "length"),
        "lower_link": ("per_leg", "length"),
        "upper_link": ("per_leg", "length"),
        "base_angle_deg": ("per_leg", "angle360"),
        "platform_angle_deg": ("per_leg", "angle360"),
        "active_angle_zero_deg": ("per_leg", "angle180"),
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


# Keys a file may leave out: None here means "derived" (platform_angle_deg: equal to
# base_angle_deg) or "not enforced" (the cone and tilt limits).
_OPTIONAL = {
    "bottom.slider_zero": 0.0,
    "top.base_angle_deg": [0.0, 120.0, 240.0],
    "top.platform_angle_deg": None,
    "top.active_angle_zero_deg": 0.0,
    "top.s_joint_cone_deg": None,
    "top.tilt_limit_deg": None,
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
            if k not in x and f"{prefix}{k}" not in _OPTIONAL:
                raise self.fail(f"{prefix}{k}", "missing key")
        out = {}
        for k, kind in schema.items():
            given = x.get(k, _OPTIONAL.get(f"{prefix}{k}"))
            out[k] = None if given is None else self.value(given, f"{prefix}{k}", kind)
        return out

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
        if kind == "angle360":
            v = self.number(x, key)
            if not -360.0 <= v <= 360.0:
                raise self.fail(key, f"must be an angle in [-360, 360] degrees, got {v!r}")
            return v
        if kind == "angle90":
            v = self.number(x, key)
            if not 0.0 < v < 90.0:
                raise self.fail(key, f"must be an angle in (0, 90) degrees, got {v!r}")
            return v
        tag = kind[0]
        if tag == "per_leg":  # one value for every leg, or an array of three
            if isinstance(x, list):
                arr = self.array(x, 3, key, "values (one per leg) or a single value")
                return tuple(self.value(v, f"{key}[{i}]", kind[1]) for i, v in enumerate(arr))
            v = self.value(x, key, kind[1])
            return (v, v, v)
        if tag == "vec":
            return self.vec(x, kind[1], key)
        if tag == "per_leg_vec":  # one vector for every leg, or an array of three
            if isinstance(x, list) and x and all(isinstance(v, list) for v in x):
                arr = self.array(x, 3, key, "vectors (one per slider) or a single vector")
                return tuple(self.vec(v, kind[1], f"{key}[{i}]") for i, v in enumerate(arr))
            v = self.vec(x, kind[1], key)
            return (v, v, v)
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

    dirs = []
    per_slider = len(set(b["rail_direction"])) > 1
    for i, (ux, uy) in enumerate(b["rail_direction"]):
        norm = math.hypot(ux, uy)
        if norm == 0.0:
            key = f"bottom.rail_direction[{i}]" if per_slider else "bottom.rail_direction"
            raise rd.fail(key, "must be a nonzero vector, got [0, 0]")
        dirs.append((ux / norm, uy / norm))
    mx, my = (sum(d[k] for d in dirs) for k in (0, 1))
    mx, my = mx / math.hypot(mx, my), my / math.hypot(mx, my)
    closest = min(mx * d[0] + my * d[1] for d in dirs)  # cos of the widest deviation
    if per_slider and closest < math.cos(_RAIL_SPREAD_MAX):
        raise rd.fail(
            "bottom.rail_direction",
            f"the sliders' directions differ by more than {math.degrees(_RAIL_SPREAD_MAX):g}"
            " deg from their mean: the rails must run side by side",
        )
    u = (mx, my)

    # Rail lines: the lines through each a_i along u_i; their spread across the mean u
    # (rails that differ in direction have no one width: within 1 - cos of their spread).
    offsets = [_cross(a, u) for a in b["slider_reference"]]
    spread = max(offsets) - min(offsets)
    L = b["rail_width"]
    if abs(spread - L) > (_RAIL_WIDTH_RTOL + 1.0 - closest) * L:
        raise rd.fail(
            "bottom.rail_width",
            f"is {L!r} but the rail lines through bottom.slider_reference are "
            f"{spread!r} apart (perpendicular to bottom.rail_direction)",
        )

    zero = b["slider_zero"]
    bottom = BottomGeometry(
        rail_direction=u,
        rail_width=L,
        slider_reference=tuple(
            (a[0] + z * ui[0], a[1] + z * ui[1])
            for a, z, ui in zip(b["slider_reference"], zero, dirs, strict=True)
        ),
        slider_zero=zero,
        rail_directions=tuple(dirs) if per_slider else None,
        platform_joints=b["platform_joints"],
        rod_lengths=b["rod_lengths"],
        stroke=b["stroke"],
        rod_sides=b["rod_sides"],
    )
    optional = {k: None if t[k] is None else math.radians(t[k]) for k in _LIMITS}
    top = TopGeometry(
        base_radius=t["base_radius"],
        platform_radius=t["platform_radius"],
        lower_link=t["lower_link"],
        upper_link=t["upper_link"],
        active_angle=tuple(math.radians(a) for a in t["active_angle_deg"]),
        s_joint_cone=optional["s_joint_cone_deg"],
        tilt_limit=optional["tilt_limit_deg"],
        base_angle_deg=t["base_angle_deg"],
        platform_angle_deg=t["platform_angle_deg"] or t["base_angle_deg"],
        active_angle_zero_deg=t["active_angle_zero_deg"],
    )
    _check_leg_planes(rd, top)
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


_LIMITS = ("s_joint_cone_deg", "tilt_limit_deg")


def _check_leg_planes(rd: _Reader, t: TopGeometry) -> None:
    """The leg planes must fix q_x, q_y (two independent joint axes) and the platform
    joints must turn psi_z (a regular in-plane system, derivation/top.py)."""
    tangents = [(-math.sin(a), math.cos(a)) for a in t.base_angle]
    gram = [[sum(v[r] * v[c] for v in tangents) for c in range(2)] for r in range(2)]
    spread = gram[0][0] * gram[1][1] - gram[0][1] ** 2
    if not spread >= HOME_MARGIN:
        raise rd.fail(
            "top.base_angle_deg",
            f"the leg planes {list(t.base_angle_deg)} deg do not fix the platform's "
            f"sideways position (their joint axes are parallel: Gram determinant "
            f"{spread:.3g})",
        )
    w, turn, _ = _leg_plane_weights(t)
    if not abs(turn) >= HOME_MARGIN * max(t.platform_radius):
        raise rd.fail(
            "top.platform_angle_deg",
            f"the platform joints at {list(t.platform_angle_deg)} deg do not fix psi_z "
            f"(the leg planes' constraint on it vanishes: {turn:.3g})",
        )


def _leg_plane_weights(t: TopGeometry) -> tuple[list[float], float, float]:
    """w with sum_i w_i t_i = 0 over the joint axes t_i (each w_i the 2x2 determinant
    of the other two), signed so that the leg planes' psi_z term at psi = 0,
    sum_i w_i r_c,i cos(alpha_i - beta_i), is positive; that term; and the sign used
    (derivation/symbols.py's plane_sign)."""
    tan = [(-math.sin(a), math.cos(a)) for a in t.base_angle]
    w = [_cross(tan[(i + 1) % 3], tan[(i + 2) % 3]) for i in range(3)]
    turn = sum(
        w[i] * t.platform_radius[i] * math.cos(t.base_angle[i] - t.platform_angle[i])
        for i in range(3)
    )
    sign = -1.0 if turn < 0.0 else 1.0
    return [sign * x for x in w], sign * turn, sign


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
    parts += [("bottom.rail_width", b.rail_width), ("needle_length", g.needle_length)]
    for key in ("base_radius", "platform_radius", "lower_link", "upper_link"):
        legs = getattr(t, key)
        alike = len(set(legs)) == 1  # most likely one value in the file: name the key so
        parts += [(f"top.{key}" if alike else f"top.{key}[{i}]", v) for i, v in enumerate(legs)]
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


def rail_sides(b: BottomGeometry) -> tuple[int, int]:
    """Per rail line k (slider 1's, slider 2's), the sign of (x - a_k) x u_k on the side
    of the other rail: the inside of docs/conventions.md's rule 3."""
    (a1, a2), (u1, u2) = b.slider_reference[:2], b.directions[:2]
    inside = (_cross(a2, u1) - _cross(a1, u1), _cross(a1, u2) - _cross(a2, u2))
    return tuple(1 if x > 0 else -1 for x in inside)  # type: ignore[return-value]


def _bottom_home_legs(g: Geometry) -> list[tuple[float, float]]:
    """Per leg, (w.u_i, disc) at home; d_i = w.u_i - sigma_i sqrt(disc), w = B_i - a_i."""
    b = g.bottom
    px, py, phi = g.home[0], g.home[1], g.home[2]
    c, s = math.cos(phi), math.sin(phi)
    legs = []
    for (ax, ay), (bx, by), rho, u in zip(
        b.slider_reference, b.platform_joints, b.rod_lengths, b.directions, strict=True
    ):
        w = (px + c * bx - s * by - ax, py + s * bx + c * by - ay)
        legs.append((w[0] * u[0] + w[1] * u[1], rho * rho - _cross(w, u) ** 2))
    return legs


def _rotation(psi_x: float, psi_y: float, psi_z: float) -> list[list[float]]:
    """R_bc = Rx(psi_x) Ry(psi_y) Rz(psi_z)."""
    cx, sx, cy, sy = math.cos(psi_x), math.sin(psi_x), math.cos(psi_y), math.sin(psi_y)
    cz, sz = math.cos(psi_z), math.sin(psi_z)
    return [
        [cy * cz, -cy * sz, sy],
        [sx * sy * cz + cx * sz, -sx * sy * sz + cx * cz, -sx * cy],
        [-cx * sy * cz + sx * sz, cx * sy * sz + sx * cz, cx * cy],
    ]


def _top_home_pose(g: Geometry) -> tuple[list[float], list[list[float]], float]:
    """(q, R_bc, tilt) at home: the parasitic q_x, q_y, psi_z from the leg planes.

    Leg i's plane holds its platform joint: t_i . (q + R c_i) = 0, linear in q_x, q_y
    and in (cos psi_z, sin psi_z) (derivation/top.py derives the same). The weights w
    (sum w_i t_i = 0) eliminate q: tan psi_z = -sum w P / sum w Q; then q_x, q_y by
    least squares over the three (consistent) planes. The loader's own numbers.
    """
    t = g.top
    q_z, psi_x, psi_y = g.home[3], g.home[4], g.home[5]
    m = _rotation(psi_x, psi_y, 0.0)
    w, _, _ = _leg_plane_weights(t)
    tan = [(-math.sin(a), math.cos(a), 0.0) for a in t.base_angle]
    pq = []
    for i in range(3):
        a_i = sum(tan[i][k] * m[k][0] for k in range(3))
        b_i = sum(tan[i][k] * m[k][1] for k in range(3))
        cb, sb, rc = (
            math.cos(t.platform_angle[i]),
            math.sin(t.platform_angle[i]),
            t.platform_radius[i],
        )
        pq.append((rc * (cb * a_i + sb * b_i), rc * (-sb * a_i + cb * b_i)))
    psi_z = math.atan2(
        -sum(w[i] * pq[i][0] for i in range(3)), sum(w[i] * pq[i][1] for i in range(3))
    )
    r = [pq[i][0] * math.cos(psi_z) + pq[i][1] * math.sin(psi_z) for i in range(3)]
    gxx = sum(v[0] * v[0] for v in tan)
    gxy = sum(v[0] * v[1] for v in tan)
    gyy = sum(v[1] * v[1] for v in tan)
    rx = -sum(tan[i][0] * r[i] for i in range(3))
    ry = -sum(tan[i][1] * r[i] for i in range(3))
    det = gxx * gyy - gxy * gxy
    q = [(gyy * rx - gxy * ry) / det, (gxx * ry - gxy * rx) / det, q_z]
    R = _rotation(psi_x, psi_y, psi_z)
    return q, R, math.acos(max(-1.0, min(1.0, R[2][2])))


def _top_home_legs(g: Geometry) -> list[tuple[float, float]]:
    """Per leg, (rho, h): the S joint's radial offset from the base joint, and height."""
    t = g.top
    q, R, _ = _top_home_pose(g)
    legs = []
    for i in range(3):
        ca, sa = math.cos(t.base_angle[i]), math.sin(t.base_angle[i])
        rc, b = t.platform_radius[i], t.platform_angle[i]
        c = (rc * math.cos(b), rc * math.sin(b))
        o3 = [q[k] + R[k][0] * c[0] + R[k][1] * c[1] for k in range(3)]
        legs.append((o3[0] * ca + o3[1] * sa - t.base_radius[i], o3[2]))
    return legs


def _home_active_angles(g: Geometry) -> list[tuple[float | None, float | None]]:
    """Per top leg, (physical theta_i1, reading theta_i1 - o_i) at home, or Nones."""
    t = g.top
    out = []
    for i, (rho, h) in enumerate(_top_home_legs(g)):
        theta = _active_angle(t.lower_link[i], t.upper_link[i], rho, h)
        out.append((None, None) if theta is None else (theta, theta - t.active_angle_zero[i]))
    return out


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
    angles = _home_active_angles(g)
    for i, (rho, h) in enumerate(_top_home_legs(g)):
        theta = angles[i][1]
        if theta is None:
            raise GeometryError(
                src,
                "home",
                f"top leg {i + 1} cannot reach its spherical joint at the home "
                f"pose (distance {math.hypot(rho, h):.4f}, links {t.lower_link[i]!r} + "
                f"{t.upper_link[i]!r})",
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
    rows = []
    for i, ((wu, disc), rho) in enumerate(zip(_bottom_home_legs(g), b.rod_lengths, strict=True)):
        u = b.directions[i]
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
        if not min(b.rail_margins(joint)) > m * scale:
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
    _, _, tilt = _top_home_pose(g)
    if not math.cos(g.home[4]) + math.cos(g.home[5]) > m:
        raise GeometryError(src, "home", "cos psi_x + cos psi_y must be > 0 (top rule 3)")
    if t.tilt_limit is not None and not tilt <= t.tilt_limit - m:
        raise GeometryError(
            src,
            "top.tilt_limit_deg",
            f"the home tilt {math.degrees(tilt):.4f} deg is not inside the tilt limit "
            f"{math.degrees(t.tilt_limit):g} deg",
        )
    lo, hi = t.active_angle
    angles = _home_active_angles(g)
    for i, (rho, h) in enumerate(_top_home_legs(g)):
        theta, reading = angles[i]
        l1, l2 = t.lower_link[i], t.upper_link[i]
        if theta is None or reading is None:
            continue  # reported by _check_home_assembly
        if not lo + m <= reading <= hi - m:
            raise GeometryError(
                src,
                "top.active_angle_deg",
                f"top leg {i + 1}: the home active angle {math.degrees(reading):.4f} deg is "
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


def home_actuators(
    geometry: Geometry, sides: tuple[int, int, int] | None = None
) -> tuple[float, float, float, float, float, float]:
    """Actuator values at the home pose: (d_1, d_2, d_3, theta_11, theta_21, theta_31).

    ``sides[i]`` picks the bottom root: the one with sign((B_i - s_i) . u) == sides[i]
    (docs/conventions.md's home sides, (+1, -1, +1) for the default geometry). theta_i1 is
    the encoder reading (physical angle - top.active_angle_zero_deg), in radians with the
    paper's sign (knee outward). Uses the loader's own home math.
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
    thetas = []
    for i, (_, theta) in enumerate(_home_active_angles(geometry)):
        if theta is None:
            raise GeometryError(
                geometry.source,
                "home",
                f"top leg {i + 1} cannot reach its spherical joint at the home pose",
            )
        thetas.append(theta)
    return (ds[0], ds[1], ds[2], thetas[0], thetas[1], thetas[2])
