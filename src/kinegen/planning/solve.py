"""``plan``: the static entry/target poses, then the two-phase trajectory, with errors
that name the binding limit when no plan exists."""

import time
from dataclasses import dataclass, field

import casadi
import numpy as np

from ..robot import Robot
from . import heap, limits, ocp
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
    state: dict = field(default_factory=dict, repr=False)  # staged solutions, for warm starts
    robot_hash: str = ""

    @property
    def approach(self):
        return self.phases[0]

    @property
    def insertion(self):
        return self.phases[1]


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


def _diagnose(module, f, kin, options, task, start_pose, x_entry, x_target, durations, status):
    """The solver failed: the elastic twin (IPOPT over the knot-wise problem, one slack
    per limit group) names the limits that would have to give."""
    n = int(options.knots)

    def build(elastic):
        b = Builder(module, f, options, elastic)
        ta, ti = (None, None) if durations is None else durations
        q0 = b.ik(start_pose)
        approach = Phase(b, "approach", casadi.DM(start_pose), q0, n, ta)
        insertion = Phase(b, "insertion", approach.X[:, -1], approach.Q[:, -1], n, ti)
        entry_constraints(b, approach, task)
        insertion_constraints(b, insertion, task)
        approach.guess(b.opti, start_pose, x_entry, kin, options)
        slowest = 1.5 * task.depth / options.insertion_speed
        insertion.guess(b.opti, x_entry, x_target, kin, options, slowest)
        objective = approach.jerk_cost(b) + insertion.jerk_cost(b)
        if durations is None:
            objective = approach.T + insertion.T
        return b, objective, None

    what = "no trajectory satisfies the limits"
    e, objective, _ = build(elastic=True)
    try:
        sol = e.solve(objective)
    except RuntimeError:
        raise PlanningError(f"{what}: {status} and so did the diagnosis") from None
    binding = limits.binding(sol, e.groups)
    if not binding:
        # The relaxed twin reaches every target without giving any limit: the task is
        # feasible as far as the limits go and it is the solver that failed.
        raise PlanningError(
            f"the solver failed ({status}) though the relaxed problem needs no limit to "
            f"give: a convergence failure, not a limit; try other knots (now "
            f"{int(options.knots)}) or the other solver"
        )
    raise PlanningError(what, binding)


_PROBLEMS = {}  # (solver, geometry hash, knots, fixed time, bounds) -> ocp.Staged, built once


def staged_problem(robot, module, f, options, fixed_time):
    """The cached staged problem of this geometry, knot count and limit set."""
    key = (
        options.solver,
        _hash(robot),
        int(options.knots),
        bool(fixed_time),
        # the rate limits, the insertion speed and the jerk weight are parameters
        options.singularity_margin,
        options.max_duration,
    )
    problem = _PROBLEMS.get(key)
    if problem is None:
        if len(_PROBLEMS) >= 8:
            _PROBLEMS.pop(next(iter(_PROBLEMS)))
        problem = _PROBLEMS[key] = ocp.Staged(module, f, options, int(options.knots), fixed_time)
    return problem


def _trajectory(
    robot, module, f, options, task, start_pose, start_q, guess, durations, warm=None, **kw
):
    """Solve the staged problem with the chosen solver; if FATROP fails, with IPOPT from
    the same start (recorded as ``fallback``). ``guess`` = (x_entry, x_target,
    durations guess) for a cold start, or ``warm`` a previous (X, P) (a start point)
    or (X, P, lam_g, lam_x) (a previous solution of this problem: a re-plan). ``start_point``
    (keyword): the minimum-jerk step that only starts minimum time (each phase's jerk in
    its own normalized time, looser tolerances: ``ocp.Staged.configure``, ``set_task``)."""
    from dataclasses import replace

    def attempt(opts, start_guess=guess, start=warm):
        return _trajectory_with(
            robot, module, f, opts, task, start_pose, start_q, start_guess, durations, start, **kw
        )

    # IPOPT's first attempt, which a retry with the other barrier follows, is capped
    # (ocp.FIRST_MAX_ITER): a stalled barrier used to spend all of max_iter first
    cap = min(int(options.max_iter), ocp.FIRST_MAX_ITER)
    if options.solver == "ipopt" and "mu_strategy" not in options.solver_options:
        phases, stats = attempt(replace(options, max_iter=cap))
    else:
        phases, stats = attempt(options)
    if phases is None and options.solver == "fatrop" and options.fallback:
        first = stats
        phases, stats = attempt(replace(options, solver="ipopt", solver_options={}, max_iter=cap))
        _carry(stats, first, "fallback_from", ("solver", "return_status", "iterations"))
    if (
        phases is None
        and stats["solver"] == "ipopt"
        and (options.fallback or options.solver == "ipopt")
    ):
        # IPOPT failed with one barrier strategy: once more from the same start with the
        # other (ocp.OTHER_BARRIER), unless the caller chose one
        mine = options.solver_options if options.solver == "ipopt" else {}
        if "mu_strategy" not in mine:
            first = stats
            other = {**mine, **ocp.OTHER_BARRIER[durations is not None]}
            phases, stats = attempt(replace(options, solver="ipopt", solver_options=other))
            _carry(stats, first, "retried_from", ("return_status", "iterations"))
            if "fallback_from" in first:
                stats["fallback_from"] = first["fallback_from"]
    acceptable = stats["return_status"] == "Solved_To_Acceptable_Level"
    if phases is not None and acceptable and not kw.get("start_point"):
        # IPOPT stopped on its acceptable tolerances: a stall (mu collapsed early, heavy
        # regularization), not an optimum. Restart once from that point with its
        # multipliers, as a re-plan does (measured: a minimum-time plan stalled at
        # 11.13 s restarts to the 7.50 s optimum in 16 iterations).
        again, more = attempt(options, None, stats["state"])
        if again is not None:
            _carry(more, stats, "restarted_from", ("return_status", "iterations"))
            phases, stats = again, more
    return phases, stats


def _carry(stats, earlier, key, fields):
    """Record in ``stats`` (a later attempt's) the earlier attempt's ``fields`` under
    ``key`` and add its solve, build and evaluation time."""
    stats[key] = {k: earlier[k] for k in fields}
    for k in ("solve", "build", "eval"):
        stats["seconds"][k] += earlier["seconds"][k]


def _trajectory_with(
    robot, module, f, options, task, start_pose, start_q, guess, durations, warm, start_point=False
):
    t0 = time.perf_counter()
    problem = staged_problem(robot, module, f, options, durations is not None)
    replan = warm is not None and len(warm) == 4
    problem.configure(
        options.solver,
        options.tolerance,
        options.max_iter,
        options.verbose,
        options.solver_options,
        options.expand,
        replan,
        start_point,
    )
    # normalized for IPOPT only: FATROP's first step, normalized, crept on its
    # constraint violation (1e-6 -> 8e-8 in 500 full steps at 50 knots; its tolerance
    # is fixed when its solver is built), in seconds 16-20 iterations
    normalized = start_point and options.solver == "ipopt"
    problem.set_task(task, start_pose, start_q, durations, options, normalized)
    if warm is not None:
        multipliers = {"lam_g": warm[2], "lam_x": warm[3]} if replan else {}
        problem.initial(warm[0], warm[1], **multipliers)
    else:
        x_entry, x_target, t_guess = guess
        problem.guess(robot, task, start_pose, x_entry, x_target, t_guess)
    t_set = time.perf_counter()
    with _quiet(not options.verbose), heap.kept():
        stats, sol = problem.solve()
    ok = bool(stats.get("success", False))
    if options.verbose:
        print(
            f"{options.solver}: {stats.get('return_status')} "
            f"in {stats.get('iter_count')} iterations"
        )
    t_end = time.perf_counter()
    solve = float(stats.get("t_wall_total", 0.0) or 0.0)
    # the solver's own wall time split: evaluating the NLP's functions and derivatives,
    # the rest (the linear algebra, the line search)
    evals = sum(float(v) for k, v in stats.items() if k.startswith("t_wall_nlp_"))
    stats = {
        "solver": options.solver,
        "return_status": _status_text(options.solver, stats.get("return_status", "unknown")),
        "success": ok,
        "iterations": int(stats.get("iter_count", -1)),
        "seconds": {
            "build": t_end - t0 - solve,
            "solve": solve,
            "set": t_set - t0,
            "eval": evals,
        },
    }
    if not ok:
        return None, stats
    X, U, P = problem.read(sol)
    lam_g = np.asarray(sol["lam_g"], dtype=float).ravel()
    lam_x = np.asarray(sol["lam_x"], dtype=float).ravel()
    return _phases(problem, X, U, P), {**stats, "state": (X, P, lam_g, lam_x)}


def _status_text(solver, status):
    """IPOPT reports a name; FATROP a number (0: converged, anything else: not)."""
    if solver == "fatrop" and not isinstance(status, str):
        return "Solve_Succeeded" if int(status) == 0 else f"Not_Converged (fatrop {int(status)})"
    return str(status)


def _phases(problem, X, U, P):
    """PhasePlans (knots in seconds, physical units) from the staged solution."""
    n, AS, PS = problem.n, ocp.ACTUATOR_SCALE, ocp.POSE_SCALE
    phases = []
    for i, name in enumerate(("approach", "insertion")):
        cols = slice(i * n, i * n + n + 1)
        T = float(X[18 + i, 0])
        x = X[:, cols]
        phases.append(
            PhasePlan(
                name,
                np.linspace(0.0, T, n + 1),
                (P[:, cols] * PS[:, None]).T,
                (x[0:6] * AS[:, None]).T,
                (x[6:12] * AS[:, None]).T / T,
                (x[12:18] * AS[:, None]).T / T**2,
                (U[6:12, i * n : i * n + n] * AS[:, None]).T / T**3,
            )
        )
    return phases


class _quiet:
    """Silence the C-level stdout/stderr of CasADi and the solvers (NaN-evaluation
    warnings, banners) for the duration of a solve; verbose keeps them."""

    def __init__(self, enabled=True):
        self.enabled = enabled

    def __enter__(self):
        import os
        import sys

        if not self.enabled:
            return self
        sys.stdout.flush()
        sys.stderr.flush()
        self.saved = [os.dup(1), os.dup(2)]
        self.null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(self.null, 1)
        os.dup2(self.null, 2)

    def __exit__(self, *exc):
        import os

        if not self.enabled:
            return False
        os.dup2(self.saved[0], 1)
        os.dup2(self.saved[1], 2)
        for fd in (*self.saved, self.null):
            os.close(fd)
        return False


def _slow_durations(kin, options, task, start_pose, x_entry, x_target):
    """Durations within which the minimum-jerk blends keep every rate limit."""
    slowest = 1.5 * task.depth / options.insertion_speed
    return (
        blend_duration(start_pose, x_entry, kin, options),
        blend_duration(x_entry, x_target, kin, options, slowest),
    )


def plan(task, start=None, options=None, robot=None, previous=None):
    """Plan the approach to the entry and the straight insertion to the target.

    task: ``Task(entry, target)`` (mm, {s}); start: actuators (6,) (default home);
    options: ``PlanOptions``; robot: ``kinegen.robot.Robot`` (default geometry);
    previous: a ``Plan`` of the same robot and knots to warm-start from (re-planning
    when the target moves: the static solve and the minimum-jerk step are skipped).
    With ``options.refine`` the 1 kHz replay (NumPy FK) is checked for limits crossed
    between knots, and a plan that crosses one is re-planned with twice the knots.
    Raises ``PlanningError`` naming the binding limit when no plan exists, and
    ``KinematicsError`` when the start configuration itself is invalid.
    """
    from dataclasses import replace

    from .options import MAX_KNOTS
    from .replay import between_knots

    robot = robot or Robot.default()
    options = options or PlanOptions()
    result = _plan_once(task, start, options, robot, previous)
    for _ in range(int(options.refine)):
        check = between_knots(result, robot)
        fast = max(check[f"{p.name}_max_velocity_ratio_1kHz"] for p in result.phases)
        result.stats["between_knots"] = check
        if not check["limit_violations_1kHz"] and fast <= 1 + 1e-6:
            return result
        knots = min(2 * int(result.options.knots), MAX_KNOTS)
        if knots == result.options.knots:
            break
        result = _plan_once(task, start, replace(result.options, knots=knots), robot, None)
    if options.refine:
        check = between_knots(result, robot)
        result.stats["between_knots"] = check
        if check["limit_violations_1kHz"]:
            raise PlanningError(
                f"the plan crosses a limit between knots even at {result.options.knots} "
                f"knots: {check['first_violation']}"
            )
    return result


def _plan_once(task, start, options, robot, previous):
    """Plan the approach to the entry and the straight insertion to the target.

    task: ``Task(entry, target)`` (mm, {s}); start: actuators (6,) (default home);
    options: ``PlanOptions``; robot: ``kinegen.robot.Robot`` (default geometry);
    previous: a ``Plan`` of the same robot and knots to warm-start from (re-planning
    when the target moves: the static solve and the minimum-jerk step are skipped).
    Raises ``PlanningError`` naming the binding limit when no plan exists, and
    ``KinematicsError`` when the start configuration itself is invalid.
    """
    t0 = time.perf_counter()
    robot = robot or Robot.default()
    options = options or PlanOptions()
    if not isinstance(task, Task):
        raise TypeError(f"task must be a kinegen.planning.Task, got {type(task).__name__}")
    module, f = casadi_functions(robot.geometry)
    start_q = np.asarray(module.HOME_ACTUATORS if start is None else start, dtype=float)
    if start_q.shape != (6,) or not np.all(np.isfinite(start_q)):
        raise ValueError(f"start needs 6 finite actuator values, got {np.ravel(start_q).tolist()}")
    start_pose = robot.fk(start_q)
    t_load = time.perf_counter()
    runs = []  # stats of every trajectory solve
    phases = state = None
    kind = "time" if options.durations is None else "jerk"
    if previous is not None and previous.state.get(kind) is not None:
        same = previous.options.knots == options.knots and previous.robot_hash == _hash(robot)
        if same:
            phases, stats = _trajectory(
                robot,
                module,
                f,
                options,
                task,
                start_pose,
                start_q,
                None,
                options.durations,
                warm=previous.state[kind],
            )
            runs.append(stats)
            if phases is not None:
                state = {kind: stats.pop("state")}
                if options.objective == "jerk" and options.durations is None:
                    phases = None  # the minimum-time plan only set the durations
    t_static = time.perf_counter()
    static_stats = {}
    if phases is None:
        x_entry, x_target, static_stats = _static(module, f, options, task, start_pose)
        t_static = time.perf_counter()
        phases, state, more = _cold(
            robot, module, f, options, task, start_pose, start_q, x_entry, x_target, state
        )
        runs.extend(more)
    phases[1].t += phases[0].t[-1]
    t_end = time.perf_counter()
    last = runs[-1]
    return Plan(
        task,
        options,
        start_q,
        phases,
        phases[0].pose[-1],
        phases[1].pose[-1],
        {
            "solver": last["solver"],
            "return_status": last["return_status"],
            "iterations": last["iterations"],
            "iterations_all": [r["iterations"] for r in runs],
            "solvers_all": [r["solver"] for r in runs],
            "fallbacks": [r["fallback_from"] for r in runs if "fallback_from" in r],
            "warm_started": not static_stats,
            "load_seconds": t_load - t0,
            "static_seconds": t_static - t_load if static_stats else 0.0,
            "trajectory_seconds": t_end - t_static,
            "total_seconds": t_end - t0,
            # build: problem set-up and CasADi's NLP/solver set-up; solve: the solver
            "build_seconds": sum(r["seconds"]["build"] for r in runs),
            "solve_seconds": sum(r["seconds"]["solve"] for r in runs),
            "eval_seconds": sum(r["seconds"]["eval"] for r in runs),
            "trajectory_solves": len(runs),
            "static_iterations": int(static_stats.get("iter_count", -1)),
        },
        state=state or {},
        robot_hash=_hash(robot),
    )


_HASHES = {}  # geometry file sha256 -> inputs hash


def _hash(robot):
    """The geometry's inputs hash, once per process: it hashes the generator's sources
    (about 20 ms, 3 times per plan before) and depends on the geometry only through its
    file's sha256."""
    from .. import render

    key = robot.geometry.sha256
    if key not in _HASHES:
        _HASHES[key] = render.inputs_hash(robot.geometry)
    return _HASHES[key]


def _cold(robot, module, f, options, task, start_pose, start_q, x_entry, x_target, state):
    """Minimum time from a cold start wanders (T overshoots, then the solver creeps back
    with mu already tiny). From the minimum-jerk plan over durations the blend can
    surely run in, it is a short local descent."""
    state = dict(state or {})
    runs = []
    args = (robot, module, f, options, task, start_pose, start_q)
    durations = options.durations
    diag = (module, f, robot.kin, options, task, start_pose, x_entry, x_target)
    if durations is None:
        slow = _slow_durations(robot.kin, options, task, start_pose, x_entry, x_target)
        # minimum jerk in normalized time: only a start point for minimum time, so each
        # phase's jerk may be weighed in its own time (ocp.Staged.set_task)
        feasible, stats = _trajectory(*args, (x_entry, x_target, slow), slow, start_point=True)
        runs.append(stats)
        if feasible is None:
            _diagnose(*diag, slow, _failed(stats))
        # the start point only: the multipliers belong to the minimum-jerk objective
        fastest, stats = _trajectory(*args, None, None, warm=stats["state"][:2])
        runs.append(stats)
        if fastest is None:
            _diagnose(*diag, None, _failed(stats))
        state["time"] = stats.pop("state")
        phases = fastest
        if options.objective == "jerk":
            durations = tuple(MIN_JERK_STRETCH * p.duration for p in fastest)
    if durations is not None:
        guess = (x_entry, x_target, durations)
        phases, stats = _trajectory(*args, guess, durations)
        runs.append(stats)
        if phases is None:
            _diagnose(*diag, durations, _failed(stats))
        state["jerk"] = stats.pop("state")
    return phases, state, runs


def _failed(stats):
    return f"{stats['solver']} failed ({stats['return_status']})"
