"""The optimal-control problems, written with casadi.Opti over pose decision variables.

Poses are the decision variables because the IK is closed form and smooth: the
actuators are q = IK(pose) as an SX graph, and every actuator, angle, cone, tilt and
singularity limit is a constraint on functions of the pose. The actuators follow a
piecewise-cubic trajectory (constant jerk per interval, (q, q', q'') continuous): the
same polynomial the replay and a controller interpolate.

Two phases share one problem: (a) approach from the start at rest to a pose whose
needle tip is at the entry with its axis along (target - entry), at rest; (b) straight
insertion to the target, the tip on the line and the axis along it at every knot. The
roll about the needle axis is free throughout (the task is 5-DoF).
"""

import time

import casadi
import numpy as np

from . import limits

# Typical sizes (mm, rad) that scale the pose and actuator variables and the distances.
POSE_SCALE = np.array([10.0, 10.0, 0.1, 10.0, 0.1, 0.1])
ACTUATOR_SCALE = np.array([10.0, 10.0, 10.0, 0.1, 0.1, 0.1])


class Builder:
    """One Opti problem: variables, constraint groups, and what to read back."""

    def __init__(self, module, functions, options, elastic=False):
        self.module, self.f, self.options, self.elastic = module, functions, options, elastic
        self.opti = casadi.Opti()
        self.groups = []
        home = np.asarray(module.HOME_POSE, dtype=float)
        self.home_dets = np.asarray(functions["limit_terms"](pose=home)["dets"]).ravel()
        self.ik = functions["ik"]
        self.started = time.perf_counter()

    def knots(self, poses, where, reach=False):
        """q, tip, axis of the columns of ``poses``; their limits become groups."""
        out = limits.knot_function(self.module).map(poses.shape[1])(pose=poses)
        margin = self.options.singularity_margin
        lim = out["limits"]
        self.groups += limits.pose_groups(self.module, lim, self.home_dets, margin, where, reach)
        return out["q"], out["tip"], out["axis"]

    def solve(self, objective):
        self.python_seconds = time.perf_counter() - self.started  # the Opti calls
        penalty = limits.apply(self.opti, self.groups, self.elastic)
        if self.elastic:
            objective = penalty + 1e-6 * objective
        self.opti.minimize(objective)
        ipopt = {
            "print_level": 5 if self.options.verbose else 0,
            "sb": "yes",
            "tol": self.options.tolerance,
            "constr_viol_tol": 1e-10,  # the line constraints: the replay's deviation
            "max_iter": self.options.max_iter,
            # monotone mu stalls on the free-time problem (tried: 3x the iterations)
            "mu_strategy": "adaptive",
        }
        if self.options.solver == "ipopt":
            ipopt.update(self.options.solver_options)
        # No expand: the mapped knot Function (SX inside) keeps one copy of the IK and
        # of its derivatives; expanding inlines 2N copies and builds the Hessian over
        # all of them, 5-10 x slower to set up for a few ms per iteration less.
        plugin = {"expand": False, "print_time": False, "record_time": True}
        self.opti.solver("ipopt", plugin, ipopt)
        t0 = time.perf_counter()
        try:
            from .solve import _quiet

            with _quiet(not self.options.verbose):
                return self.opti.solve()
        finally:
            # Opti builds the NLP Functions and IPOPT inside solve(): the build is what
            # the solve's own wall time (record_time) does not cover.
            total = time.perf_counter() - t0
            try:
                solve = self.opti.stats().get("t_wall_total", float("nan"))
            except RuntimeError:  # failed before IPOPT ran: all of it was the build
                solve = 0.0
            self.seconds = {"build": total - solve + self.python_seconds, "solve": solve}


def static_poses(b, task, start_pose, nearest=False):
    """Entry pose (tip at the entry, axis along the line) and target pose (tip at the
    target, same axis), each nearest its predecessor. Returns (x, objective, gaps):
    x (6, 2) MX. ``nearest``: the tips only as close as the limits allow (the
    diagnosis of an unreachable line), gaps their distances from entry and target."""
    opti = b.opti
    x = opti.variable(6, 2)
    _, tip_e, axis_e = b.knots(x[:, 0], "at the entry", reach=nearest)
    _, tip_t, axis_t = b.knots(x[:, 1], "at the target", reach=nearest)
    axes = casadi.horzcat(axis_e, axis_t)
    e1, e2 = task.normals()
    gaps = casadi.vertcat(casadi.norm_2(tip_e - task.entry), casadi.norm_2(tip_t - task.target))
    if not nearest:
        opti.subject_to(tip_e == task.entry)
        opti.subject_to(tip_t == task.target)
    for e in (e1, e2):
        opti.subject_to(casadi.mtimes(e.reshape(1, 3), axes) == 0)
    opti.subject_to(casadi.mtimes(task.axis.reshape(1, 3), axes) >= 0.5)
    scale = casadi.DM(1.0 / POSE_SCALE)
    objective = casadi.sumsqr((x[:, 0] - start_pose) * scale)
    objective += casadi.sumsqr((x[:, 1] - x[:, 0]) * scale)
    if nearest:
        tips = casadi.vertcat(tip_e - task.entry, tip_t - task.target)
        objective = casadi.sumsqr(tips) + 1e-6 * objective
    opti.set_initial(x, np.column_stack([start_pose, start_pose]))
    return x, objective, gaps


class Phase:
    """One phase: poses X (6, N+1), actuators Q = IK(X) and their rates V at the knots.

    Between knots each actuator is the cubic Hermite polynomial of (q, q') at the two
    knots: C1, piecewise-constant jerk, the position-velocity-time (PVT) interpolation
    servo drives run. Its accelerations at both ends of an interval and its jerk are
    linear in (q, q'), so the only equalities are the task's. Rates are decision
    variables in normalized time tau = t / T and units of ACTUATOR_SCALE (the standard
    time-scaling of a free-time problem); V, A, J are the physical ones.
    """

    def __init__(self, b, name, x0, q0, n, duration):
        opti = b.opti
        self.name, self.n = name, n
        self.x_free = casadi.diag(casadi.DM(POSE_SCALE)) @ opti.variable(6, n)
        self.X = casadi.horzcat(x0, self.x_free)
        q_ik, self.tips, self.axes = b.knots(self.x_free, name)
        # Lifted: the actuators are variables tied to the IK by equalities, so the
        # objective and the rate limits are quadratic/linear in them and the IK's
        # curvature enters only through the multipliers (far better Newton steps).
        unscale_q = casadi.diag(casadi.DM(ACTUATOR_SCALE))
        self.q_free = unscale_q @ opti.variable(6, n)
        opti.subject_to(casadi.diag(casadi.DM(1.0 / ACTUATOR_SCALE)) @ (self.q_free - q_ik) == 0)
        self.Q = casadi.horzcat(q0, self.q_free)
        zero = casadi.DM.zeros(6, 1)
        self.vt = opti.variable(6, n - 1)
        vt = casadi.horzcat(zero, self.vt, zero)  # at rest at both ends
        if duration is None:
            self.T = opti.variable()
            opti.subject_to(opti.bounded(0.1, self.T, b.options.max_duration))
        else:
            self.T = casadi.DM(duration)
        dt = 1.0 / n
        dq = casadi.diag(casadi.DM(1.0 / ACTUATOR_SCALE)) @ (self.Q[:, 1:] - self.Q[:, :-1])
        v0, v1 = vt[:, :-1], vt[:, 1:]
        a_start = (6 * dq - dt * (4 * v0 + 2 * v1)) / dt**2
        a_end = (-6 * dq + dt * (2 * v0 + 4 * v1)) / dt**2
        self.jt = (-12 * dq + 6 * dt * (v0 + v1)) / dt**3
        unscale = casadi.diag(casadi.DM(ACTUATOR_SCALE))
        self.V = unscale @ vt / self.T
        self.A = unscale @ casadi.horzcat(a_start, a_end[:, -1]) / self.T**2
        self.J = unscale @ self.jt / self.T**3
        self.h = self.T / n
        self._rate_groups(b, unscale @ self.vt, unscale @ casadi.horzcat(a_start, a_end))

    def _rate_groups(self, b, v, a):
        """|v| <= vmax T, |a| <= amax T^2 in normalized time: linear in v, a and T."""
        vmax, amax = b.options.velocity_limits(), b.options.acceleration_limits()
        for j, name in enumerate(limits.ACTUATORS):
            unit = "mm" if j < 3 else "rad"
            for what, expr, bound, f in (
                ("velocity", v, vmax, self.T),
                ("acceleration", a, amax, self.T**2),
            ):
                b.groups.append(
                    limits.Group(
                        f"{self.name}: {what} of {name}",
                        expr[j, :],
                        -bound[j],
                        bound[j],
                        f"{unit}/s" if what == "velocity" else f"{unit}/s^2",
                        0.1 * bound[j],
                        f,
                    )
                )

    def jerk_cost(self, b):
        """Integral of the squared jerk, each actuator over its acceleration limit."""
        jerk = casadi.diag(casadi.DM(ACTUATOR_SCALE / b.options.acceleration_limits())) @ self.jt
        return casadi.sumsqr(jerk) / self.n / self.T**5

    def guess(self, opti, x_start, x_end, kin, options, lower=0.0):
        """Minimum-jerk blend of the poses; actuator rates from its IK."""
        n = self.n
        tau = np.linspace(0.0, 1.0, n + 1)
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        X = x_start[:, None] + (x_end - x_start)[:, None] * s
        opti.set_initial(self.x_free, X[:, 1:])
        q = kin.ik(X.T).value
        opti.set_initial(self.q_free, q[1:].T)
        vt = np.gradient(q / ACTUATOR_SCALE, tau, axis=0)
        opti.set_initial(self.vt, vt[1:-1].T)
        if not isinstance(self.T, casadi.DM):
            opti.set_initial(self.T, self._time_guess(q, options, lower))
        return X

    def warm(self, opti, phase_plan):
        """Start from a solved plan of the same knots (poses, actuators, rates, T)."""
        opti.set_initial(self.x_free, phase_plan.pose[1:].T)
        opti.set_initial(self.q_free, phase_plan.q[1:].T)
        T = phase_plan.duration
        opti.set_initial(self.vt, (phase_plan.qd[1:-1] * T / ACTUATOR_SCALE).T)
        if not isinstance(self.T, casadi.DM):
            opti.set_initial(self.T, T)

    @staticmethod
    def _time_guess(q, options, lower):
        """Long enough for the blend's peak rates (1.9 x and 5.8 x the mean ones)."""
        span = np.ptp(q, axis=0)
        t_v = 1.875 * span / options.velocity_limits()
        t_a = np.sqrt(5.77 * span / options.acceleration_limits())
        return float(max(1.0, lower, 1.2 * t_v.max(), 1.2 * t_a.max()))


def blend_duration(x_start, x_end, kin, options, lower=0.0, n=50):
    """A duration in which the minimum-jerk blend of the poses keeps the rate limits."""
    tau = np.linspace(0.0, 1.0, n + 1)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    X = x_start[:, None] + (x_end - x_start)[:, None] * s
    return Phase._time_guess(kin.ik(X.T).value, options, lower)


def insertion_constraints(b, phase, task):
    """Tip on the line and axis along it at knots 1..N, advancing to the target."""
    opti = b.opti
    tips, axes = phase.tips, phase.axes
    e1, e2 = task.normals()
    rel = tips - casadi.repmat(casadi.DM(task.entry), 1, phase.n)
    for e in (e1, e2):
        row = casadi.DM(e).T
        opti.subject_to(casadi.mtimes(row, rel) == 0)
        opti.subject_to(casadi.mtimes(row, axes) == 0)
    s = casadi.horzcat(0, casadi.mtimes(casadi.DM(task.axis).T, rel))
    opti.subject_to(s[-1] == task.depth)
    step = s[1:] - s[:-1]
    opti.subject_to(step >= 0)  # the needle never retracts
    b.groups.append(
        limits.Group(
            "needle insertion speed",
            step * phase.n,
            -np.inf,
            b.options.insertion_speed,
            "mm/s",
            0.1 * b.options.insertion_speed,
            phase.T,
        )
    )


def entry_constraints(b, phase, task):
    """The approach ends with the tip at the entry and the axis along the line."""
    tips, axes = phase.tips[:, -1], phase.axes[:, -1]
    e1, e2 = task.normals()
    b.opti.subject_to(tips == task.entry)
    for e in (e1, e2):
        b.opti.subject_to(casadi.mtimes(casadi.DM(e).T, axes) == 0)
    b.opti.subject_to(casadi.mtimes(casadi.DM(task.axis).T, axes) >= 0.5)
