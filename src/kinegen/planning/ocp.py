"""The two-phase trajectory as a staged optimal-control problem (one stage per knot).

FATROP exploits the stage structure (a Riccati recursion instead of a sparse LDL^T of
the whole KKT system); its structure detection reads the layout from casadi.Opti when
every stage's variables come in order, state x_k then control u_k, each gap-closing
constraint is written ``x_{k+1} == f(x_k, u_k)`` and every other constraint involves
one stage only. IPOPT solves the same problem, so both are available on one layout.

Knots 0..n are the approach, n..2n the insertion (knot n is the entry, shared). Per
knot, in scaled units (POSE_SCALE, ACTUATOR_SCALE):

- state x_k (21): pose (6), actuators q (6), normalized velocities v = dq/dtau (6)
  (tau = t / T of the phase), the two phase durations T_a, T_i (global variables,
  carried from stage to stage by T_{k+1} = T_k, as FATROP needs), and the needle's
  advance s along the insertion axis (mm / 10);
- control u_k (19): normalized acceleration a and jerk j of interval k (6 + 6), the
  pose step (6) and the advance step (1).

The dynamics are linear (the constant-jerk cubic, equal to the Hermite cubic of
(q, q') at the two knots that a PVT servo drive interpolates); all the kinematics is in
the per-stage constraints q_k = IK(pose_k), the limits of pose_k and the line. Between
knots the velocity is a quadratic in tau whose middle Bernstein coefficient is
v + a h / 2: bounding it with the two knot values bounds the velocity on the whole
interval (the convex-hull property), and the acceleration is linear, so the rate limits
hold between knots, not only at them.

The task (start, entry, axis, normals, depth) and the fixed durations are
``opti.parameter``s: one problem per (geometry, knots, objective, limits), built once
and solved again for every task, which is what makes a re-plan cheap.
"""

import casadi
import numpy as np

from . import limits

POSE_SCALE = np.array([10.0, 10.0, 0.1, 10.0, 0.1, 0.1])
ACTUATOR_SCALE = np.array([10.0, 10.0, 10.0, 0.1, 0.1, 0.1])
S_SCALE = 10.0
NX, NU = 21, 13
SOLVERS = ("fatrop", "ipopt")


class Staged:
    """The parametric staged problem for one (module, knots, fixed/free time, options)."""

    def __init__(self, module, functions, options, n, fixed_time):
        self.module, self.n, self.fixed_time = module, n, fixed_time
        self.options = options
        opti = self.opti = casadi.Opti()
        knot = limits.knot_function(module)
        home = np.asarray(module.HOME_POSE, dtype=float)
        home_dets = np.asarray(functions["limit_terms"](pose=home)["dets"]).ravel()
        p = self.p = {
            "start_pose": opti.parameter(6),
            "start_q": opti.parameter(6),
            "entry": opti.parameter(3),
            "axis": opti.parameter(3),
            "e1": opti.parameter(3),
            "e2": opti.parameter(3),
            "depth": opti.parameter(),
            "durations": opti.parameter(2),
        }
        ps, qs = casadi.DM(POSE_SCALE), casadi.DM(ACTUATOR_SCALE)
        vmax = casadi.DM(options.velocity_limits() / ACTUATOR_SCALE)
        amax = casadi.DM(options.acceleration_limits() / ACTUATOR_SCALE)
        jerk_w = casadi.DM(ACTUATOR_SCALE / options.acceleration_limits())
        dt = 1.0 / n
        K = 2 * n + 1
        # Stage K is a copy of the last knot's state: it gives knot 2n (whose pose is
        # a control) a successor, since the last stage of an OCP has no controls.
        self.X, self.U = [], []
        for k in range(K + 1):
            self.X.append(opti.variable(NX))
            if k < K:
                self.U.append(opti.variable(NU if k < K - 1 else 6))
        objective = 0
        # One mapped call of the knot Function for every stage but the first (whose
        # pose is the given start): CasADi differentiates one copy of it.
        poses = casadi.horzcat(*[u[0:6] for u in self.U[1:]]) * casadi.repmat(ps, 1, K - 1)
        outs = knot.map(K - 1)(pose=poses)
        for k in range(K):
            x, u = self.X[k], self.U[k]
            q, v, a = x[0:6], x[6:12], x[12:18]
            Ta, Ti, s = x[18], x[19], x[20]
            pose = u[0:6] * ps
            T = Ta if k < n else Ti
            if k < K - 1:
                j, ds = u[6:12], u[12]
                nxt = casadi.vertcat(
                    q + dt * v + dt**2 / 2 * a + dt**3 / 6 * j,
                    v + dt * a + dt**2 / 2 * j,
                    a + dt * j,
                    Ta,
                    Ti,
                    s + ds,
                )
            else:
                nxt = x
            opti.subject_to(self.X[k + 1] == nxt)
            if k == 0:
                opti.subject_to(pose == p["start_pose"])
                opti.subject_to(q * qs == p["start_q"])
                opti.subject_to(casadi.vertcat(v, a) == 0)
                opti.subject_to(s == 0)
                if fixed_time:
                    opti.subject_to(casadi.vertcat(Ta, Ti) == p["durations"])
                else:
                    opti.subject_to(opti.bounded(0.1, Ta, options.max_duration))
                    opti.subject_to(opti.bounded(0.1, Ti, options.max_duration))
            else:
                out = {name: value[:, k - 1] for name, value in outs.items()}
                opti.subject_to(q * qs - out["q"] == 0)
                self._limit_rows(out["limits"], home_dets)
                tip, axis = out["tip"], out["axis"]
                rel = tip - p["entry"]
                if k == n:
                    opti.subject_to(rel == 0)
                    opti.subject_to(casadi.vertcat(v, a) == 0)
                if k >= n:
                    opti.subject_to(casadi.vertcat(p["e1"].T @ axis, p["e2"].T @ axis) == 0)
                    if k == n:
                        opti.subject_to(p["axis"].T @ axis >= 0.5)
                if k > n:
                    opti.subject_to(casadi.vertcat(p["e1"].T @ rel, p["e2"].T @ rel) == 0)
                    opti.subject_to(p["axis"].T @ rel - s * S_SCALE == 0)
                if k == K - 1:
                    opti.subject_to(s * S_SCALE == p["depth"])
                    opti.subject_to(casadi.vertcat(v, a) == 0)
            if k < K - 1:
                # Rates in normalized time: |v| <= vmax T and |a| <= amax T^2 at the
                # knot, and the velocity's middle Bernstein coefficient on the interval.
                opti.subject_to(opti.bounded(-vmax * T, v, vmax * T))
                opti.subject_to(opti.bounded(-vmax * T, v + dt / 2 * a, vmax * T))
                opti.subject_to(opti.bounded(-amax * T**2, a, amax * T**2))
                if k < n:
                    opti.subject_to(ds == 0)
                else:
                    speed = options.insertion_speed / S_SCALE
                    opti.subject_to(opti.bounded(0, ds * n, speed * Ti))
                smooth = casadi.sumsqr(jerk_w * j) / n
                if fixed_time:
                    objective += smooth / T**5
                else:
                    objective += options.jerk_weight * smooth
                if options.path_weight and k > 0:
                    step = u[0:6] - self.U[k - 1][0:6]
                    objective += options.path_weight * casadi.sumsqr(step) * n
        if not fixed_time:
            objective += self.X[-1][18] + self.X[-1][19]
        opti.minimize(objective)
        self.solver = None

    def _limit_rows(self, lim, home_dets):
        """Strokes, active angles, tilt, S-joint cones and singularity margins."""
        m, opti = self.module, self.opti
        margin = self.options.singularity_margin
        d_lo, d_hi = casadi.DM(m.STROKE_MIN), casadi.DM(m.STROKE_MAX)
        opti.subject_to(opti.bounded(d_lo, lim[0:3], d_hi))
        opti.subject_to(opti.bounded(m.THETA_MIN, lim[3:6], m.THETA_MAX))
        opti.subject_to(lim[6] >= m.COS_TILT_LIMIT)
        opti.subject_to(lim[7:10] >= m.COS_CONE_LIMIT)
        ratio = lim[10:14] * casadi.DM(np.sign(home_dets) / np.abs(home_dets))
        opti.subject_to(ratio >= margin)

    def configure(self, solver, tolerance, max_iter, verbose, extra, expand=False):
        """Pick the solver (once per problem: Opti rebuilds it only when asked)."""
        key = (solver, tolerance, max_iter, verbose, tuple(sorted(extra.items())), expand)
        if self.solver == key:
            return
        plugin = {"expand": expand, "print_time": False, "record_time": True}
        if solver == "fatrop":
            plugin["structure_detection"] = "auto"
            plugin["debug"] = False
            inner = {
                "print_level": 5 if verbose else 0,
                "tol": tolerance,
                "constr_viol_tol": 1e-8,
                "max_iter": max_iter,
            }
            if not self.fixed_time:  # always warm-started: a small barrier keeps it near
                inner["mu_init"] = 1e-3
            inner.update(extra)
            plugin["fatrop"] = inner
            self.opti.solver("fatrop", plugin)
        else:
            inner = {
                "print_level": 5 if verbose else 0,
                "sb": "yes",
                "tol": tolerance,
                "constr_viol_tol": 1e-10,
                "max_iter": max_iter,
                "mu_strategy": "adaptive",
            }
            inner.update(extra)
            self.opti.solver("ipopt", plugin, inner)
        self.solver = key

    def set_task(self, task, start_pose, start_q, durations):
        opti, p = self.opti, self.p
        e1, e2 = task.normals()
        opti.set_value(p["start_pose"], start_pose)
        opti.set_value(p["start_q"], start_q)
        opti.set_value(p["entry"], task.entry)
        opti.set_value(p["axis"], task.axis)
        opti.set_value(p["e1"], e1)
        opti.set_value(p["e2"], e2)
        opti.set_value(p["depth"], task.depth)
        opti.set_value(p["durations"], durations if durations is not None else (1.0, 1.0))

    def guess(self, robot, task, start_pose, x_entry, x_target, durations):
        """Minimum-jerk blends of the poses; actuator rates from their IK."""
        n = self.n
        tau = np.linspace(0.0, 1.0, n + 1)
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        blends = [
            start_pose[:, None] + (x_entry - start_pose)[:, None] * s,
            x_entry[:, None] + (x_target - x_entry)[:, None] * s,
        ]
        X = np.zeros((NX, 2 * n + 2))
        P = np.zeros((6, 2 * n + 1))
        J = np.zeros((6, 2 * n))
        dt = 1.0 / n
        for i, B in enumerate(blends):
            q = _finite_rows(robot.kin.ik(B.T).value) / ACTUATOR_SCALE
            a = np.gradient(np.gradient(q, tau, axis=0), tau, axis=0)
            a[[0, -1]] = 0.0
            cols = slice(i * n, i * n + n + 1)
            P[:, cols] = B / POSE_SCALE[:, None]
            J[:, i * n : i * n + n] = (np.diff(a, axis=0) / dt).T
        # The states by the dynamics themselves (every gap closed, only the IK rows
        # off by the difference of the integrated and the blended actuators).
        X[0:6, 0] = _finite_rows(robot.kin.ik(start_pose[None]).value)[0] / ACTUATOR_SCALE
        for k in range(2 * n):
            q, v, a, j = X[0:6, k], X[6:12, k], X[12:18, k], J[:, k]
            X[0:6, k + 1] = q + dt * v + dt**2 / 2 * a + dt**3 / 6 * j
            X[6:12, k + 1] = v + dt * a + dt**2 / 2 * j
            X[12:18, k + 1] = a + dt * j
        X[18], X[19] = durations
        X[20, n:-1] = task.progress(robot.needle_tip((P[:, n:] * POSE_SCALE[:, None]).T)) / S_SCALE
        X[:, -1] = X[:, -2]
        self.initial(X, P, J)

    def initial(self, X, P, J=None):
        """Set the states X (NX, 2n+2), the scaled poses P (6, 2n+1) and the jerks J
        (6, 2n; default: those that reach each next acceleration)."""
        opti, dt = self.opti, 1.0 / self.n
        for k, var in enumerate(self.X):
            opti.set_initial(var, X[:, k])
        for k, var in enumerate(self.U):
            if k == len(self.U) - 1:
                opti.set_initial(var, P[:, k])
                continue
            j = (X[12:18, k + 1] - X[12:18, k]) / dt if J is None else J[:, k]
            opti.set_initial(var, np.concatenate([P[:, k], j, [X[20, k + 1] - X[20, k]]]))

    def solve(self):
        return self.opti.solve()

    def read(self, sol):
        """States (NX, 2n+2: the last a copy), controls (NU, 2n), scaled poses (6, 2n+1)."""
        X = np.column_stack([np.asarray(sol.value(x)).ravel() for x in self.X])
        U = [np.asarray(sol.value(u)).ravel() for u in self.U]
        P = np.column_stack([u[0:6] for u in U])
        return X, np.column_stack(U[:-1]), P


def _finite_rows(q):
    """Rows of q with a NaN (a blend pose out of reach near the workspace edge) replaced
    by the linear interpolation of the finite ones: a NaN initial value would stop
    CasADi (``v.is_regular()``) instead of letting the solver find the way round."""
    q = np.array(q, dtype=float)
    good = np.all(np.isfinite(q), axis=1)
    if good.all():
        return q
    if good.sum() < 2:
        raise ValueError("the initial guess has fewer than two reachable knots")
    idx = np.arange(len(q))
    for c in range(q.shape[1]):
        q[~good, c] = np.interp(idx[~good], idx[good], q[good, c])
    return q
