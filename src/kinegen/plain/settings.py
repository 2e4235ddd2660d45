"""Solver settings: tolerances, iteration bounds and polish steps, in one typed place.

The renderer writes these into every generated module (the NumPy module's constants,
CasADi's unrolled Newton steps) and hands them to the C context; the C file's double
build uses the same numbers (tests/test_settings.py compares its macros with these).
Length tolerances are in units of the geometry's LENGTH_UNIT (its longest rod / 250 mm)
and the top residuals in units of its TOP_RESIDUAL_SCALE: the generated module scales them.
"""

from dataclasses import asdict, dataclass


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
    track_steps: int = 5  # Newton steps from a previous state (bottom_fk with previous)
    # A previous state beyond these bounds (x LENGTH_UNIT mm, rad) is BAD_INPUT: it
    # carries no information about the mode and its distance would overflow.
    previous_length_max: float = 1e4
    previous_angle_max: float = 1e4
    seed_angle_max: float = 64.0  # rad; a Newton seed beyond it is BAD_INPUT
    dedupe_tol: float = 1e-8  # x LENGTH_UNIT mm (rad for phi): polished roots as one
    root_imag_tol: float = 1e-6  # relative; near-double roots polished then deduplicated
    residual_tol: float = 1e-6  # x LENGTH_UNIT^2 mm^2 of |c_i|^2 - rho_i^2
    singular_tol: float = 1e-12  # relative determinant
    top_residual_tol: float = 1e-10  # x TOP_RESIDUAL_SCALE mm^2 of D_ij after the polish
    top_dedupe_tol: float = 1e-7  # rad: two polished modes closer than this are one
    # Near-real roots of P are kept generously: two modes sharing nearly one theta_22
    # make a near-double root that rounding can turn complex; a spurious candidate costs
    # a Newton solve and then fails the residual test or repeats a mode (deduplicated).
    top_root_imag_tol: float = 1e-2
    # Newton from a real root converges in 3-6 steps; a start that has not converged
    # within this many is a spurious one (it would fail the residual test anyway).
    top_polish_max_iter: int = 24
    top_step_max: float = 0.1  # rad: a longer Newton step is shortened to this
    top_accuracy_tol: float = 1e-9  # rad: |J^-1 D| after the polish
    top_pair_tol: float = 1e-2  # back-substituted pairs kept with |D_13| below this x scale
    track_tol: float = 1e-13  # rad: a top tracking step this small is the last
    # CasADi's FK is Newton unrolled from a seed (the previous state): from within a few
    # mm / degrees 4-5 steps reach machine precision, the rest is margin.
    casadi_bottom_newton_steps: int = 8
    casadi_top_newton_steps: int = 10

    def rendered(self):
        """{name: Python literal} for the templates (repr: exact for floats)."""
        return {k: repr(v) for k, v in asdict(self).items()}


SETTINGS = SolverSettings()
