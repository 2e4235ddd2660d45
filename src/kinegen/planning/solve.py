"""``plan``: the static entry/target poses, then the two-phase trajectory, with errors
that name the binding limit when no plan exists."""

import time
from dataclasses import dataclass, field

import casadi
import numpy as np

from ..robot import Robot
from . import limits
from .model import casadi_functions
from .options import PlanOptions
from .problem import (
    Builder,
    Phase,
    blend_duration,
    entry_constraints,
    insertion_constraints,
    static_poses,
)
from .task import Task

MIN_JERK_STRETCH = 1.5  # default durations of a minimum-jerk plan: 1.5 x the minimum times


class PlanningError(ValueError):
    """No plan: the message names the limits that bind (``binding``)."""

    def __init__(self, what, binding=()):
        self.binding = list(binding)
        text = what if not self.binding else f"{what}: " + "; ".join(self.binding)
        super().__init__(text)


@dataclass
class PhasePlan:
    """One phase at its knots: t (N+1,), pose/q/qd (N+1, 6); qdd (N+1, 6) the
    acceleration at the start of each interval (the last: at the end); jerk (N, 6)."""

    name: str
    t: np.ndarray
    pose: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    jerk: np.ndarray

    @property
    def duration(self):
        return float(self.t[-1] - self.t[0])


@dataclass
class Plan:
    task: Task
    options: PlanOptions
    start_q: np.ndarray
    phases: list
    entry_pose: np.ndarray
    target_pose: np.ndarray
    stats: dict = field(default_factory=dict)

    @property
    def approach(self):
        return self.phases[0]

    @property
    def insertion(self):
        return self.phases[1]


def _solve_or_diagnose(build, what):
    """Solve; if IPOPT fails, solve the elastic twin and name the limits that bind."""
    b, objective, read = build(elastic=False)
    try:
        sol = b.solve(objective)
        return read(sol), {**b.opti.stats(), "seconds": b.seconds}
    except RuntimeError:
        status = b.opti.stats().get("return_status", "unknown")
    e, objective, _ = build(elastic=True)
    try:
        sol = e.solve(objective)
    except RuntimeError:
        raise PlanningError(f"{what}: IPOPT failed ({status}) and so did the diagnosis") from None
    binding = limits.binding(sol, e.groups)
    if not binding:
        raise PlanningError(f"{what}: IPOPT failed ({status}) though no limit binds")
    raise PlanningError(what, binding)


def _static(module, f, options, task, start_pose):
    b = Builder(module, f, options)
    x, objective, _ = static_poses(b, task, start_pose)
    try:
        sol = b.solve(objective)
        x = np.asarray(sol.value(x))
        return x[:, 0], x[:, 1], b.opti.stats()
    except RuntimeError:
        status = b.opti.stats().get("return_status", "unknown")
    # Diagnosis: the tips as close to entry and target as every limit allows.
    d = Builder(module, f, options)
    _, objective, gaps = static_poses(d, task, start_pose, nearest=True)
    try:
        sol = d.solve(objective)
    except RuntimeError:
        raise PlanningError(f"the needle line is out of reach: IPOPT failed ({status})") from None
    gap_e, gap_t = np.asarray(sol.value(gaps)).ravel()
    which = "entry" if gap_e > 1e-3 else "target"
    gap = gap_e if which == "entry" else gap_t
    if gap <= 1e-3:
        raise PlanningError(f"the needle line is reachable but IPOPT failed ({status})")
    where = "at the entry" if which == "entry" else "at the target"
    binding = [n for n in limits.active(sol, d.groups) if n.startswith(where)]
    raise PlanningError(
        f"the {which} is outside the workspace along this axis: the nearest tip is "
        f"{gap:.3f} mm away, {where} the limits that bind are",
        [n.removeprefix(where + ": ") for n in binding] or ["none found"],
    )


def _trajectory(module, f, kin, options, task, start_pose, x_entry, x_target, durations, warm=None):
    n = int(options.knots)

    def build(elastic):
        b = Builder(module, f, options, elastic)
        ta, ti = (None, None) if durations is None else durations
        q0 = b.ik(start_pose)
        approach = Phase(b, "approach", casadi.DM(start_pose), q0, n, ta)
        insertion = Phase(b, "insertion", approach.X[:, -1], approach.Q[:, -1], n, ti)
        entry_constraints(b, approach, task)
        insertion_constraints(b, insertion, task)
        if warm is None:
            approach.guess(b.opti, start_pose, x_entry, kin, options)
            slowest = 1.5 * task.depth / options.insertion_speed
            insertion.guess(b.opti, x_entry, x_target, kin, options, slowest)
        else:
            approach.warm(b.opti, warm[0])
            insertion.warm(b.opti, warm[1])
        if durations is None:
            smooth = approach.smoothing_cost(b) + insertion.smoothing_cost(b)
            objective = approach.T + insertion.T + options.jerk_weight * smooth
        else:
            objective = approach.jerk_cost(b) + insertion.jerk_cost(b)
        objective += options.path_weight * (approach.path_cost() + insertion.path_cost())
        return b, objective, lambda sol: [_read(sol, p) for p in (approach, insertion)]

    what = "no trajectory satisfies the limits"
    return _solve_or_diagnose(build, what)


def _slow_durations(kin, options, task, start_pose, x_entry, x_target):
    """Durations within which the minimum-jerk blends keep every rate limit."""
    slowest = 1.5 * task.depth / options.insertion_speed
    return (
        blend_duration(start_pose, x_entry, kin, options),
        blend_duration(x_entry, x_target, kin, options, slowest),
    )


def _read(sol, phase):
    T = float(sol.value(phase.T))
    t = np.linspace(0.0, T, phase.n + 1)
    value = lambda x: np.atleast_2d(np.asarray(sol.value(x))).T  # noqa: E731
    return PhasePlan(
        phase.name,
        t,
        value(phase.X),
        value(phase.Q),
        value(phase.V),
        value(phase.A),
        value(phase.J),
    )


def plan(task, start=None, options=None, robot=None):
    """Plan the approach to the entry and the straight insertion to the target.

    task: ``Task(entry, target)`` (mm, {s}); start: actuators (6,) (default home);
    options: ``PlanOptions``; robot: ``kinegen.robot.Robot`` (default geometry).
    Raises ``PlanningError`` naming the binding limit when no plan exists, and
    ``KinematicsError`` when the start configuration itself is invalid.
    """
    t0 = time.perf_counter()
    robot = robot or Robot.default()
    options = options or PlanOptions()
    module, f = casadi_functions(robot.geometry)
    start_q = np.asarray(module.HOME_ACTUATORS if start is None else start, dtype=float)
    start_pose = robot.fk(start_q)
    t_load = time.perf_counter()
    x_entry, x_target, static_stats = _static(module, f, options, task, start_pose)
    t_static = time.perf_counter()
    durations = options.durations
    args = (module, f, robot.kin, options, task, start_pose, x_entry, x_target)
    runs = []  # stats of every trajectory solve (the minimum-time one warm-started)
    if durations is None:
        # Minimum time from a cold start wanders (T overshoots, then IPOPT creeps back
        # with mu already tiny: 500+ iterations at 100 knots). From the minimum-jerk
        # plan over durations the blend can surely run in, it is a short local descent.
        slow = _slow_durations(robot.kin, options, task, start_pose, x_entry, x_target)
        feasible, warm_stats = _trajectory(*args, slow)
        fastest, stats = _trajectory(*args, None, warm=feasible)
        runs.extend([warm_stats, stats])
        phases = fastest
        if options.objective == "jerk":
            durations = tuple(MIN_JERK_STRETCH * p.duration for p in fastest)
    if durations is not None:
        phases, stats = _trajectory(*args, durations)
        runs.append(stats)
    phases[1].t += phases[0].t[-1]
    t_end = time.perf_counter()
    return Plan(
        task,
        options,
        start_q,
        phases,
        x_entry,
        x_target,
        {
            "load_seconds": t_load - t0,
            "static_seconds": t_static - t_load,
            "trajectory_seconds": t_end - t_static,
            "total_seconds": t_end - t0,
            # build: Opti calls and CasADi's NLP/IPOPT setup; solve: IPOPT's wall time
            "build_seconds": sum(r["seconds"]["build"] for r in runs),
            "solve_seconds": sum(r["seconds"]["solve"] for r in runs),
            "trajectory_solves": len(runs),
            "ipopt_iterations": int(stats.get("iter_count", -1)),
            "ipopt_seconds": float(stats.get("t_wall_total", np.nan)),
            "static_iterations": int(static_stats.get("iter_count", -1)),
        },
    )
