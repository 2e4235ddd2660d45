"""The numeric calibration model: named parameters, the FK of a candidate geometry and
the identification Jacobian, all from the SymPy model in ``derivation/calibration.py``.

The parameter table (``parameter_table``) names every calibration parameter, its unit
kind, its key in the geometry TOML file (or why it has none) and the per-leg symbols
of the derivation it moves: one row per leg for the top's radii, links and encoder
zeros, and the rail direction of each slider (the file holds a value per leg).

The derivation's expressions are turned into NumPy functions with ``sympy.lambdify``
(cse on): the calibration evaluates them for a few hundred poses per iteration, where
lambdify is fast enough and needs no generated module per candidate geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

# Angles enter the scaled Jacobian through this lever arm: a change of 1 / L_C rad
# counts like 1 mm (documented in docs/calibration.md).
L_C = 100.0
LENGTH, ANGLE = "length", "angle"


class CalibrationError(ValueError):
    """Bad measurements or an impossible request (the CLI's usage error)."""


class CalibrationFailure(CalibrationError):
    """The kinematics failed: a pose the model cannot solve (the CLI's exit status 1).

    ``rows``: the indices (into the arrays passed) of the rows that failed, where known.
    """

    def __init__(self, message: str, rows=()):
        super().__init__(message)
        self.rows = tuple(int(r) for r in rows)


class CheckFailed(CalibrationError):
    """The calibrated file's regenerated robot disagrees with the model (exit status 3)."""


@dataclass(frozen=True)
class Parameter:
    """One calibration parameter.

    name: short name used in reports and tolerance files; path: its key in the geometry
    TOML (``None`` when the file cannot hold it yet); kind: LENGTH (mm) or ANGLE (rad);
    symbols: the derivation symbols it moves by the same amount; note: for the report.
    """

    name: str
    path: str | None
    kind: str
    symbols: tuple[str, ...]
    note: str = ""

    @property
    def scale(self) -> float:
        """Its unit in the scaled Jacobian: 1 mm, or 1 / L_C rad."""
        return 1.0 if self.kind == LENGTH else 1.0 / L_C

    @property
    def unit(self) -> str:
        return "mm" if self.kind == LENGTH else "deg"


def parameter_table() -> list[Parameter]:
    """Every geometry parameter of the file, per leg and per slider, plus the slider zeros."""
    rows = [
        Parameter(
            f"rail_angle_{i}",
            f"bottom.rail_direction[{i - 1}]",
            ANGLE,
            (f"gamma_{i}",),
            f"angle of u_{i} (slider {i}'s rail) from x_s; written as [cos, sin]",
        )
        for i in (1, 2, 3)
    ]
    for i in (1, 2, 3):
        for c, k in (("x", 0), ("y", 1)):
            rows.append(
                Parameter(
                    f"a{i}_{c}", f"bottom.slider_reference[{i - 1}][{k}]", LENGTH, (f"a{i}_{c}",)
                )
            )
    for i in (1, 2, 3):
        for c, k in (("x", 0), ("y", 1)):
            rows.append(
                Parameter(
                    f"b{i}_{c}", f"bottom.platform_joints[{i - 1}][{k}]", LENGTH, (f"b{i}_{c}",)
                )
            )
    for i in (1, 2, 3):
        rows.append(Parameter(f"rho_{i}", f"bottom.rod_lengths[{i - 1}]", LENGTH, (f"rho_{i}",)))
    for i in (1, 2, 3):
        rows.append(
            Parameter(
                f"slider_zero_{i}",
                None,
                LENGTH,
                (f"z_{i}",),
                f"encoder zero of slider {i}; the same motion as a{i} along u, so it is "
                f"written into bottom.slider_reference[{i - 1}] along the rail",
            )
        )
    for name, key, sym in (
        ("r_b", "base_radius", "r_b{}"),
        ("r_c", "platform_radius", "r_c{}"),
        ("l_1", "lower_link", "l_1{}"),
        ("l_2", "upper_link", "l_2{}"),
    ):
        rows += [
            Parameter(f"{name}_{i}", f"top.{key}[{i - 1}]", LENGTH, (sym.format(i),))
            for i in (1, 2, 3)
        ]
    for name, key, sym, what in (
        ("base_angle", "base_angle_deg", "alpha", "leg {}'s plane about z_b (alpha_{})"),
        ("platform_angle", "platform_angle_deg", "beta", "joint {}'s angle in {{c}} (beta_{})"),
    ):
        rows += [
            Parameter(
                f"{name}_{i}", f"top.{key}[{i - 1}]", ANGLE, (f"{sym}_{i}",), what.format(i, i)
            )
            for i in (1, 2, 3)
        ]
    rows.append(Parameter("needle_length", "needle_length", LENGTH, ("needle_length",)))
    for i in (1, 2, 3):
        rows.append(
            Parameter(
                f"theta_zero_{i}",
                f"top.active_angle_zero_deg[{i - 1}]",
                ANGLE,
                (f"o_{i}",),
                f"encoder zero of theta_{i}1 (theta = reading + offset)",
            )
        )
    return rows


# Held by design in calibration: a turn of {b} about z_b (every alpha_i and the bottom's
# b_i together) and a turn of {c} about the needle axis (every beta_i) move no tool
# point, so the measurements fix the leg angles only up to these two gauges. Leg 1 fixes
# them, as the nominal design's frames do: x_b in leg 1's plane, x_c toward joint 1.
GAUGE_FIXED = ("base_angle_1", "platform_angle_1")


def calibration_parameters() -> list[Parameter]:
    """The parameters ``kinegen calibrate`` fits: the table less the two gauges."""
    return [p for p in parameter_table() if p.name not in GAUGE_FIXED]


def nominal_symbols(geometry) -> dict[str, float]:
    """Values of every per-leg derivation symbol for a geometry file (offsets zero)."""
    b, t = geometry.bottom, geometry.top
    out = {f"gamma_{i + 1}": math.atan2(u[1], u[0]) for i, u in enumerate(b.directions)}
    for i in range(3):
        out[f"a{i + 1}_x"], out[f"a{i + 1}_y"] = b.slider_reference[i]
        out[f"b{i + 1}_x"], out[f"b{i + 1}_y"] = b.platform_joints[i]
        out[f"rho_{i + 1}"] = b.rod_lengths[i]
        out[f"z_{i + 1}"] = 0.0
        out[f"r_b{i + 1}"] = t.base_radius[i]
        out[f"alpha_{i + 1}"] = t.base_angle[i]
        out[f"r_c{i + 1}"] = t.platform_radius[i]
        out[f"beta_{i + 1}"] = t.platform_angle[i]
        out[f"l_1{i + 1}"] = t.lower_link[i]
        out[f"l_2{i + 1}"] = t.upper_link[i]
        out[f"o_{i + 1}"] = t.active_angle_zero[i]
    out["needle_length"] = geometry.needle_length
    return {k: float(v) for k, v in out.items()}


def _lambdified(args, matrix):
    """A function of (N, len(args)) returning (N, *matrix.shape), zeros kept out."""
    import sympy as sp

    shape = matrix.shape if matrix.shape[1] != 1 else (matrix.shape[0],)
    flat = list(matrix)
    idx = [k for k, e in enumerate(flat) if e != 0]
    f = sp.lambdify(args, [flat[k] for k in idx], modules="numpy", cse=True)

    def call(values):
        n = values.shape[0]
        out = np.zeros((n, len(flat)))
        if idx:
            for k, v in zip(idx, f(*values.T), strict=True):
                out[:, k] = v
        return out.reshape((n, *shape))

    return call


@lru_cache(maxsize=1)
def _functions():
    from kinegen.derivation import calibration as dc

    m = dc.model()
    args = [*m.unknowns, *m.actuators, *m.parameters]
    names = [str(s) for s in m.parameters]
    return names, {
        k: _lambdified(args, getattr(m, k))
        for k in ("closures", "closures_x", "closures_p", "tool", "tool_x", "tool_p")
    }


class Model:
    """The kinematics of a candidate geometry: p (the parameter vector, mm and rad) is
    the change from the nominal values of ``parameters`` (default: the calibration's,
    ``calibration_parameters()``; the tolerance study takes the whole table)."""

    def __init__(self, geometry, parameters: list[Parameter] | None = None):
        self.geometry = geometry
        self.parameters = calibration_parameters() if parameters is None else parameters
        self.symbol_names, self._f = _functions()
        nominal = nominal_symbols(geometry)
        self.s0 = np.array([nominal[s] for s in self.symbol_names])
        col = {s: k for k, s in enumerate(self.symbol_names)}
        self.tie = np.zeros((len(self.symbol_names), len(self.parameters)))
        for j, prm in enumerate(self.parameters):
            for s in prm.symbols:
                self.tie[col[s], j] = 1.0
        self.scales = np.array([p.scale for p in self.parameters])
        self.names = [p.name for p in self.parameters]

    @property
    def n(self) -> int:
        return len(self.parameters)

    def symbols(self, p) -> np.ndarray:
        return self.s0 + self.tie @ np.asarray(p, float)

    def _args(self, x, q, p):
        s = np.broadcast_to(self.symbols(p), (x.shape[0], self.s0.size))
        return np.concatenate([x, q, s], axis=1)

    def closures(self, x, q, p):
        return self._f["closures"](self._args(x, q, p))

    # ------------------------------------------------------------------ the FK
    def start(self, robot, q):
        """Unknowns x (N, 12) of the nominal robot at encoder readings q, from its FK.

        ``robot`` is the generated Robot of the nominal geometry; its FK picks the
        working mode, the passive angles follow from the leg geometry, and a Newton
        polish on the nominal closures makes x exact. Rows the nominal FK refuses raise.
        """
        q = np.atleast_2d(np.asarray(q, float))
        r = robot.fk(q, check=False)
        bad = np.flatnonzero(np.asarray(r.status) != 0)
        if bad.size:
            from kinegen.status import describe_status

            i = int(bad[0])
            raise CalibrationFailure(
                f"row {i + 1}: the nominal robot's FK refuses these encoder readings "
                f"({describe_status(int(r.status[i]), int(r.leg[i]), int(r.limit[i]))}); "
                f"{bad.size} row(s) in all"
            )
        pose = np.asarray(r.value)
        par = robot.parasitic(pose)
        g = self.geometry
        x = np.zeros((len(q), 12))
        x[:, 0:3] = pose[:, 0:3]
        x[:, 3], x[:, 4], x[:, 5] = par[:, 0], par[:, 1], pose[:, 3]
        x[:, 6], x[:, 7], x[:, 8] = pose[:, 4], pose[:, 5], par[:, 2]
        from kinegen.reference import rxyz

        t = g.top
        for k in range(len(q)):
            rot = rxyz(x[k, 6], x[k, 7], x[k, 8])
            for i in range(3):
                al, be = t.base_angle[i], t.platform_angle[i]
                e = np.array([math.cos(al), math.sin(al), 0.0])
                c = t.platform_radius[i] * np.array([math.cos(be), math.sin(be), 0.0])
                o3 = x[k, 3:6] + rot @ c
                th1 = q[k, 3 + i] + t.active_angle_zero[i]
                knee = t.base_radius[i] * e + t.lower_link[i] * (
                    math.cos(th1) * e - math.sin(th1) * np.array([0.0, 0.0, 1.0])
                )
                v = o3 - knee
                x[k, 9 + i] = math.atan2(-v[2], v @ e)
        x, ok = self.solve(x, q, np.zeros(self.n))
        if not ok.all():
            i = int(np.flatnonzero(~ok)[0])
            raise CalibrationFailure(f"row {i + 1}: the nominal closures do not converge")
        return x

    def solve(self, x0, q, p, iterations=40, tol=1e-10):
        """Newton on the 12 closures from x0; (x, converged) per row."""
        x = np.array(x0, float)
        q = np.asarray(q, float)
        ok = np.zeros(len(x), bool)
        for _ in range(iterations):
            a = self._args(x, q, p)
            F = self._f["closures"](a)
            Fx = self._f["closures_x"](a)
            try:
                dx = np.linalg.solve(Fx, -F[..., None])[..., 0]
            except np.linalg.LinAlgError:
                break
            if not np.isfinite(dx).all():
                break
            x = x + dx
            step = np.abs(dx).max(axis=1)
            ok = step < tol * 1e3
            if ok.all():
                break
        F = self.closures(x, q, p)
        # bottom closures are squared lengths: divide by 2 rho to compare in mm
        s = self.symbols(p)
        rho = np.array([s[self.symbol_names.index(f"rho_{i}")] for i in (1, 2, 3)])
        res = np.concatenate([np.abs(F[:, :3]) / (2 * rho), np.abs(F[:, 3:])], axis=1).max(1)
        return x, (res < 1e-8) & np.isfinite(x).all(1)

    def track(self, x_start, q, p, steps=8, agree=0.25, keep_mode=True):
        """Predictor-corrector continuation from the nominal (p = 0, x_start) to p.

        Each of ``steps`` equal steps predicts x with dx/dp (implicit differentiation)
        and corrects it by Newton; a row is dropped (ok False) where the corrector fails,
        lands farther from the prediction than ``agree`` times the predicted step (a jump
        past a fold to another assembly, which one Newton run from x_start cannot tell
        from a solution) or, with ``keep_mode``, changes the working mode. Without it a
        knee may straighten and fold the other way along the path: the assembly is the
        same one, followed continuously (a calibrated robot measured there did so).
        """
        x = np.array(x_start, float)
        p = np.asarray(p, float)
        q = np.asarray(q, float)
        ok = np.ones(len(x), bool)
        for k in range(steps):
            pa, pb = p * k / steps, p * (k + 1) / steps
            a = self._args(x, q, pa)
            dxdp = -np.linalg.solve(self._f["closures_x"](a), self._f["closures_p"](a) @ self.tie)
            pred = x + dxdp @ (pb - pa)
            xk, conv = self.solve(pred, q, pb)
            off = np.abs(xk - pred).max(1)
            good = conv & (self.same_mode(xk, x, q, pb) if keep_mode else True)
            good &= off <= agree * np.abs(pred - x).max(1) + 1e-9
            ok &= good
            x = np.where(good[:, None], xk, x)
        return x, ok

    def same_mode(self, x, x_ref, q, p):
        """Rows where x keeps x_ref's working mode: knee signs (top rule 1) and the rod
        sides along the rail (bottom rule 1) unchanged."""
        sym = dict(zip(self.symbol_names, self.symbols(p), strict=True))
        q = np.asarray(q, float)
        th1 = q[:, 3:6] + np.array([sym[f"o_{i}"] for i in (1, 2, 3)])
        ok = (np.sin(th1 - x[:, 9:12]) * np.sin(th1 - x_ref[:, 9:12]) > 0).all(1)
        for i in (1, 2, 3):
            g = sym[f"gamma_{i}"]
            u = np.array([math.cos(g), math.sin(g)])
            sides = []
            for xx in (x, x_ref):
                c, s_ = np.cos(xx[:, 2]), np.sin(xx[:, 2])
                bx, by = sym[f"b{i}_x"], sym[f"b{i}_y"]
                big = np.stack([xx[:, 0] + c * bx - s_ * by, xx[:, 1] + s_ * bx + c * by], 1)
                a = np.array([sym[f"a{i}_x"], sym[f"a{i}_y"]])
                slider = a + (q[:, i - 1] + sym[f"z_{i}"])[:, None] * u
                sides.append((big - slider) @ u)
            ok &= sides[0] * sides[1] > 0
        return ok

    def fk(self, x_start, q, p):
        """Unknowns of the candidate geometry p at readings q, warm-started at x_start.

        Rows where one Newton run from x_start does not close the loops or lands in
        another working mode (a knee flipped) are followed from x_start by continuation
        in the parameters instead (``track``): near a knee's stretched or folded line the
        candidate geometry's assembly may legitimately lie across it, and one jump cannot
        tell that from another assembly. Raises CalibrationError naming the first row
        that neither reaches.
        """
        x, ok = self.solve(x_start, q, p)
        bad = np.flatnonzero(~(ok & self.same_mode(x, x_start, q, p)))
        if bad.size:
            x[bad], tracked = self.track(x_start[bad], q[bad], p, keep_mode=False)
            bad = bad[~tracked]
        if bad.size:
            raise CalibrationFailure(
                f"row {bad[0] + 1}: the FK of the candidate geometry does not converge in the "
                f"nominal working mode ({bad.size} row(s)); the geometry has moved too far",
                rows=bad,
            )
        return x

    def tool(self, x, q, p):
        """(N, 6): needle tip (mm) and axis (unit) in {s}."""
        return self._f["tool"](self._args(x, q, p))

    def jacobian(self, x, q, p):
        """d tool / d p (N, 6, n) at solved unknowns x: T_x dx/dp + T_p."""
        a = self._args(x, q, p)
        Fx, Fp = self._f["closures_x"](a), self._f["closures_p"](a)
        dxdp = -np.linalg.solve(Fx, Fp @ self.tie)
        return self._f["tool_x"](a) @ dxdp + self._f["tool_p"](a) @ self.tie
