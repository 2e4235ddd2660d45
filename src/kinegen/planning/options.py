"""Planning options: what the user picks, with defaults that are not geometry keys.

Velocity and acceleration limits belong to the drives and the procedure, not to the
mechanism, so they are options here (documented in docs/planning.md), not geometry.
"""

from dataclasses import dataclass, field

import numpy as np

OBJECTIVES = ("time", "jerk")
SOLVERS = ("fatrop", "ipopt")
MAX_KNOTS = 1000
# Below this, minimum time does not converge with FATROP (measured at 10, 20, 24 knots
# per phase on the demo) and IPOPT stops at a stationary point well above the minimum
# (T_i 8.2-9.0 s against 6.83-6.88 s from 30 knots on): refused, not reported optimal.
MIN_TIME_KNOTS = 30


@dataclass
class PlanOptions:
    """Options of ``plan``. Units: mm, rad, s.

    objective: "time" (minimum time, a small jerk penalty keeps it smooth) or "jerk"
      (minimum integrated squared jerk over fixed durations).
    knots: intervals per phase (approach and insertion each get ``knots``).
    durations: (approach, insertion) seconds for "jerk"; None: 1.5 x the minimum times.
    slider_velocity, slider_acceleration: |d_i'| and |d_i''| bounds (mm/s, mm/s^2).
    angle_velocity, angle_acceleration: |theta_i1'| and |theta_i1''| (rad/s, rad/s^2).
    insertion_speed: bound on the needle's advance along its axis (mm/s); the needle
      never retracts during the insertion.
    singularity_margin: every velocity-Jacobian determinant keeps its home sign and at
      least this fraction of its home magnitude.
    max_duration: upper bound of each phase (s); a plan needing longer is refused.
    jerk_weight: weight of the normalized jerk in the minimum-time objective.
    solver: "ipopt" (MUMPS, the compiled knot derivatives; the default: it converges
      on every task and knot count measured, re-plans in 3-4 iterations and its set-up
      is 0.1-2 s) or "fatrop" (structure-exploiting, the same compiled derivatives; its
      set-up, 0.3 s at 50 knots to 2 min at 500, is saved to the cache folder once per
      geometry and knot count, and it gains little from a previous plan).
    fallback: when FATROP fails, retry the same solve with IPOPT (``stats["fallbacks"]``).
    tolerance, max_iter: the solver's convergence tolerance and iteration bound.
    verbose: print the solver's iterations (and CasADi's warnings).
    expand: FATROP without the compiled kernels (no C compiler): expand the NLP to SX
      before solving (faster iterations, slower set-up, see docs/planning.md).
    refine: how many times a plan whose 1 kHz replay crosses a limit between knots is
      re-planned with twice the knots (0: no check; the plan is then not replayed).
    solver_options: extra options passed to the solver (IPOPT's or FATROP's names).
    """

    objective: str = "time"
    knots: int = 50
    durations: tuple | None = None
    slider_velocity: float = 40.0
    slider_acceleration: float = 100.0
    angle_velocity: float = 0.5
    angle_acceleration: float = 2.0
    insertion_speed: float = 5.0
    singularity_margin: float = 0.05
    max_duration: float = 120.0
    jerk_weight: float = 1e-3
    tolerance: float = 1e-6
    max_iter: int = 500
    verbose: bool = False
    expand: bool = True
    solver: str = "ipopt"
    fallback: bool = True
    refine: int = 1
    solver_options: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES}, got {self.objective!r}")
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {self.solver!r}")
        if isinstance(self.knots, bool) or int(self.knots) != self.knots:
            raise ValueError(f"knots must be an integer, got {self.knots!r}")
        if not 4 <= int(self.knots) <= MAX_KNOTS:
            raise ValueError(
                f"knots must be between 4 and {MAX_KNOTS} per phase, got {self.knots} "
                "(more knots than the 1 kHz replay has samples buy nothing)"
            )
        if self.durations is None and int(self.knots) < MIN_TIME_KNOTS:
            raise ValueError(
                f"minimum time needs at least {MIN_TIME_KNOTS} knots per phase, got "
                f"{self.knots} (fewer do not converge to the minimum); give durations "
                "for a minimum-jerk plan with fewer knots"
            )
        if not 0 <= int(self.refine) <= 4:
            raise ValueError(f"refine must be between 0 and 4, got {self.refine}")
        if int(self.max_iter) < 1:
            raise ValueError(f"max_iter must be at least 1, got {self.max_iter}")
        for name in ("tolerance", "jerk_weight"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0 or (name == "tolerance" and value == 0):
                raise ValueError(f"{name} must be finite and non-negative, got {value}")
        for name in (
            "slider_velocity",
            "slider_acceleration",
            "angle_velocity",
            "angle_acceleration",
            "insertion_speed",
            "max_duration",
        ):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be positive and finite, got {value}")
        if not 0 <= self.singularity_margin < 1:
            raise ValueError(f"singularity_margin must be in [0, 1), got {self.singularity_margin}")
        if self.durations is not None:
            d = np.asarray(self.durations, dtype=float)
            if d.shape != (2,) or not np.all(np.isfinite(d)) or np.any(d <= 0):
                raise ValueError(f"durations must be two positive seconds, got {self.durations}")
            if np.any(d < 0.1) or np.any(d > self.max_duration):
                raise ValueError(
                    f"durations must be between 0.1 s and max_duration ({self.max_duration} s) "
                    f"each, got {tuple(d.tolist())}"
                )
            self.durations = tuple(float(x) for x in d)

    def velocity_limits(self):
        return np.array([self.slider_velocity] * 3 + [self.angle_velocity] * 3)

    def acceleration_limits(self):
        return np.array([self.slider_acceleration] * 3 + [self.angle_acceleration] * 3)
