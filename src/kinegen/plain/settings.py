"""Solver settings: tolerances, iteration bounds and polish steps, in one typed place.

The renderer writes these into every generated module (the NumPy module's constants,
CasADi's unrolled Newton steps) and hands them to the C context; the C file's double
build uses the same numbers, its float build those with ``float_overrides`` applied
(tests/test_settings.py compares both blocks' macros with these).
Length tolerances are in units of the geometry's LENGTH_UNIT (its longest rod / 250 mm)
and the top residuals in units of its TOP_RESIDUAL_SCALE: the generated module scales them.
"""

from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from types import MappingProxyType

# The C float build's values where float's precision (eps 1.2e-7, a polynomial's
# coefficients rounded to ~1e-6) needs looser ones; the rest as in double.
FLOAT_OVERRIDES = MappingProxyType(
    {
        "newton_step_tol": 2e-5,  # rad; float noise in the step is ~1e-6
        "residual_tol": 1.0,  # mm^2 of |c_i|^2 - rho_i^2 (float: ~1e-2 noise)
        "dedupe_tol": 1e-3,
        "singular_tol": 1e-6,
        "polish_steps": 6,  # float roots of the polynomial are rough: Newton finishes
        "track_steps": 8,  # Newton from a previous state (fk_nearest)
        # bottom: a 1 kHz tick converges in 3 float steps; rows needing more lie near the
        # type-II singularity (8 -> 6 changed no status on the target sample, issue 14)
        "bottom_track_steps": 6,
        "bottom_step_done": 1e-4,  # x LENGTH_UNIT mm: float's noise floor (~1e-5)
        "track_tol": 1e-6,  # rad: a top tracking step this small is the last
        "top_root_imag_tol": 5e-2,  # rad: a D_13 minimum this near a double root
        "top_residual_tol": 1e-5,  # max|D| / scale after the polish
        "top_accuracy_tol": 1e-4,  # rad: |J^-1 D| after the polish
        "top_dedupe_tol": 1e-4,  # cos/sin: two modes closer are one
        # Newton from a float scan start converges in 1-6 steps; a start that needs
        # more mostly wanders (1 % of starts, the worst rows' cost: 12 such starts x 24
        # steps). 16 finds the same modes as 24 on tests/test_c_top_fk_all.py's rows.
        "top_polish_max_iter": 16,
        "c_det_reuse_tol": 1e-2,
        "c_top_isolation": 3e-4,  # rad; tried 1e-4: one twin of 15,000 rows chosen
        "c_lead_tol": 1e-6,  # float coefficients carry ~1e-6 relative noise
    }
)


@dataclass(frozen=True)
class SolverSettings:
    """Every solver's settings; the defaults are the ones the test suite verifies."""

    # Rows per block of a long NumPy batch (plain.results.in_blocks).
    block_rows: int = 16384
    # Newton on the top module (Eq. 25) from an estimated seed.
    newton_max_iter: int = 50
    # Newton from a given seed (a previous state): a seed that needs more iterations is
    # not near a regular solution (in the test workspace only rows within ~2e-3 of home's
    # top type-II determinant took more); NO_CONVERGENCE bounds the tracking FK.
    newton_seeded_max_iter: int = 10
    continuation_steps: int = 8  # fallback path from home for seeds in another mode
    newton_step_tol: float = 1e-12  # rad; the predicted next step at convergence
    newton_near: float = 1e-2  # rad; the ratio test is trusted after a step this small
    polish_steps: int = 2  # Newton steps on each bottom root
    track_steps: int = 5  # top Newton steps from a previous state (top_fk with previous)
    bottom_track_steps: int = 5  # the bottom's (bottom_fk with previous)
    # C float only (0 here, the double block has no macro): a bottom Newton run (polish,
    # tracking) stops once converged, at a step below this (x LENGTH_UNIT mm, in p and
    # |b| phi) with every residual within residual_tol, or with every residual within
    # its rounding bound; the certificate is taken at that step (issue 14: float's 6 and
    # 8 steps were its cost on the M4F). The double C runs NumPy's fixed steps (2 per
    # root, 5 from previous), as its twin.
    bottom_step_done: float = 0.0
    # A previous state beyond these bounds (x LENGTH_UNIT mm, rad) is BAD_INPUT: it
    # carries no information about the mode and its distance would overflow.
    previous_length_max: float = 1e4
    previous_angle_max: float = 1e4
    seed_angle_max: float = 64.0  # rad; a Newton seed beyond it is BAD_INPUT
    # rad; a pose angle beyond it is BAD_INPUT in the IK: no reachable pose needs it, and
    # libm's exact argument reduction of larger ones is slow on a Cortex-M4F (issue 14).
    pose_angle_max: float = 64.0
    dedupe_tol: float = 1e-8  # x LENGTH_UNIT mm (rad for phi): polished roots as one
    root_imag_tol: float = 1e-6  # relative; near-double roots polished then deduplicated
    residual_tol: float = 1e-6  # x LENGTH_UNIT^2 mm^2 of |c_i|^2 - rho_i^2
    singular_tol: float = 1e-12  # relative determinant
    top_residual_tol: float = 1e-10  # x TOP_RESIDUAL_SCALE mm^2 of D_ij after the polish
    top_dedupe_tol: float = 1e-7  # rad: two polished modes closer than this are one
    # C only (NumPy's Bernstein roots, plain/bernstein.py, need none): the derivative
    # cascade keeps a critical point where P nearly touches zero as a start, generously:
    # two modes sharing nearly one theta_22 make a near-double root that rounding can
    # turn complex; a spurious start costs a Newton solve and then fails the residual
    # test or repeats a mode (deduplicated).
    top_root_imag_tol: float = 1e-2
    # Newton from a real root converges in 3-6 steps; a start that has not converged
    # within this many is a spurious one (it would fail the residual test anyway).
    top_polish_max_iter: int = 24
    top_step_max: float = 0.1  # rad: a longer Newton step is shortened to this
    top_accuracy_tol: float = 1e-9  # rad: |J^-1 D| after the polish
    top_pair_tol: float = 1e-2  # back-substituted pairs kept with |D_13| below this x scale
    # C only: the top FK's chosen mode must be a Kantorovich-certified root with no other
    # root within this many rad (the certificate's exclusion radius), else SINGULAR.
    # 0 in double, which resolves modes 1e-9 rad apart; the float build polishes to
    # ~1e-4 rad and merges or misses modes closer than ~1e-3 rad (docs/top_fk.md).
    c_top_isolation: float = 0.0
    track_tol: float = 1e-13  # rad: a top tracking step this small is the last
    # CasADi's FK is Newton unrolled from a seed (the previous state): from within a few
    # mm / degrees 4-5 steps reach machine precision, the rest is margin.
    casadi_bottom_newton_steps: int = 8
    casadi_top_newton_steps: int = 10
    # C only. The top Newton keeps its last LU's determinant sign while |det| / max|J|^3
    # is above this (a 1e-6 step cannot flip it); sin/cos of a Newton step below
    # c_small_step rad are Taylor polynomials; a leading coefficient below c_lead_tol of
    # the largest is dropped (the polynomial's degree falls).
    c_det_reuse_tol: float = 1e-4
    c_small_step: float = 0.05
    c_lead_tol: float = 1e-12
    # The float build's values that differ (field name -> value); only the C has one.
    float_overrides: Mapping[str, float] = field(
        default_factory=lambda: FLOAT_OVERRIDES, hash=False, compare=False
    )

    def __post_init__(self):
        names = {f.name for f in fields(self)} - {"float_overrides"}
        for name, value in self.float_overrides.items():
            if name not in names:
                raise ValueError(f"float_overrides: {name!r} is not a SolverSettings field")
            if type(value) is not type(getattr(self, name)):
                raise TypeError(f"float_overrides: {name} must be {type(getattr(self, name))}")

    def for_float(self):
        """The settings of a float build: these with float_overrides applied."""
        return replace(self, **self.float_overrides, float_overrides=MappingProxyType({}))

    def rendered(self):
        """{name: Python literal} for the templates (repr: exact for floats); "float":
        the same of for_float(), for the C file's float block."""
        out = {f.name: repr(getattr(self, f.name)) for f in fields(self)}
        del out["float_overrides"]
        if self.float_overrides:
            out["float"] = self.for_float().rendered()
        return out


SETTINGS = SolverSettings()
