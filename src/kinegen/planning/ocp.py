"""The two-phase trajectory as a staged optimal-control problem (one stage per knot).

Knots 0..n are the approach, n..2n the insertion (knot n is the entry, shared): 2n + 1
stages, N = 2n intervals. Per stage, in scaled units (POSE_SCALE, ACTUATOR_SCALE):

- state x_k (21): actuators q (6), normalized velocities v = dq/dtau (6) and
  accelerations a (6) (tau = t / T of the phase), the two phase durations T_a, T_i
  (global variables, carried from stage to stage by T_{k+1} = T_k, as FATROP needs),
  and the needle's advance s along the insertion axis (mm / 10);
- control u_k (13; the last stage 6): the pose at the knot (6), the constant jerk of
  interval k (6) and the advance step (1).

The dynamics are linear (the constant-jerk cubic, equal to the Hermite cubic of
(q, q') at the two knots that a PVT servo drive interpolates); all the kinematics is in
the per-stage constraints q_k = IK(pose_k), the limits of pose_k and the line. Between
knots the velocity is a quadratic in tau whose middle Bernstein coefficient is
v + a h / 2: bounding it with the two knot values bounds the velocity on the whole
interval (the convex-hull property), and the acceleration is linear, so the rate limits
hold between knots, not only at them.

The NLP is written without casadi.Opti, as a handful of mapped stage Functions (start,
approach, entry, insertion, target), so its graph and its derivatives are one copy of
each stage's SX whatever the knot count: CasADi builds it in a fraction of a second,
its C (``codegen.py``) is small, and the stage layout is handed to FATROP directly
(``structure_detection`` "manual": N, nx, nu, ng per stage). The task, the rate limits
and the jerk weight are parameters: one problem per (geometry, knots, objective),
solved again for every task and option set.
"""

import hashlib
from pathlib import Path

import casadi
import numpy as np

from . import compiled, limits

POSE_SCALE = np.array([10.0, 10.0, 0.1, 10.0, 0.1, 0.1])
ACTUATOR_SCALE = np.array([10.0, 10.0, 10.0, 0.1, 0.1, 0.1])
S_SCALE = 10.0
NX, NU, NU_LAST = 21, 13, 6
SOLVERS = ("fatrop", "ipopt")
# IPOPT from a previous solution (a re-plan): its multipliers, a small barrier, the
# point kept where it is (the previous solution sits on its active bounds). Measured
# after a 2 mm target move on the demo and the five bench tasks at 100 knots
# (iterations): fixed durations, mu_init 1e-7: 3, 3, 4, 57, 4, 44 (1e-5: 7, 8, 10, 41,
# 32, 21; 1e-6: 5, 6, 6, 52, 5, 28; the two slow ones are tasks whose approach at 1.5 s
# is near its minimum time, where the move changes which rate limits bind); minimum
# time, the pushes 1e-5 instead of 1e-9: 15, 11, 8, 12, 11, 16 (21, 13, 11, 20, 14, 44:
# with 1e-9 the first dozen steps were cut to 3-15 % by the fraction to the boundary).
_PUSHES = (
    "warm_start_bound_push",
    "warm_start_bound_frac",
    "warm_start_slack_bound_push",
    "warm_start_slack_bound_frac",
    "warm_start_mult_bound_push",
)
WARM_IPOPT = {
    True: {"warm_start_init_point": "yes", "mu_init": 1e-7, **dict.fromkeys(_PUSHES, 1e-9)},
    False: {"warm_start_init_point": "yes", "mu_init": 1e-5, **dict.fromkeys(_PUSHES, 1e-5)},
}
# Minimum time from the minimum-jerk start point (no multipliers): the adaptive barrier
# kept below 1e-3. Measured with the rate limits as two rows each (v -+ vmax T), whose
# barrier pulled the durations up by about mu 72 n / T against the objective's unit
# gradient: with mu free the adaptive rule raised it to 0.6 on one task, T_a + T_i
# wandered to 50-200 s and IPOPT hit its 500-iteration cap (on the six bench tasks at
# 50 and 100 knots: 22-30 iterations with the cap; monotone from 1e-3: 24-43). The
# ratio rows of ``_rows`` remove most of that pull; the cap is kept as a guard.
TIME_IPOPT = {"mu_max": 1e-3}
# When IPOPT fails with its barrier strategy, the retry's, by fixed durations: the
# monotone barrier (the default there) stalled at 8 knots on the per-leg geometry
# (500 iterations of tiny steps, the dual infeasibility at 1e3) where the adaptive one
# converges in 49; for minimum time the monotone one from 1e-3 converged on the six
# bench tasks at 50 and 100 knots (24-43 iterations).
OTHER_BARRIER = {
    True: {"mu_strategy": "adaptive"},
    False: {"mu_strategy": "monotone", "mu_init": 1e-3},
}
# The iterations of IPOPT's first attempt when a retry with the other barrier follows
# (solve._trajectory): the monotone barrier stalled at 8 knots on the per-leg geometry
# and used all 500 iterations before the adaptive retry converged in 49 (the plan 5-14 s);
# the converging solves of the benchmark and its six tasks at 50-500 knots took 3-64.
FIRST_MAX_ITER = 100
# The minimum-jerk step that only starts minimum time: a start point, so to 1e-6 (its
# constraint violation crept 1e-8 -> 6e-9 over 20 full steps on one task, and on to
# the iteration cap after the acceptable-level restart). It stops on the central path
# at mu_target 1e-3 (the second step's mu_max): an interior point, away from the bounds
# the second step then moves; on the demo and the five bench tasks the two steps took
# 125 / 144 / 187 iterations in all at 50 / 100 / 200 knots instead of 147 / 164 / 207
# (the first step 8-15 instead of 10-18, the second the same within 1-4).
ROUGH_IPOPT = {"tol": 1e-4, "constr_viol_tol": 1e-6, "mu_target": 1e-3}
# A cold minimum-jerk solve over fixed durations (not a re-plan, not minimum time's
# first step) at COLD_MU_KNOTS knots per phase starts IPOPT's monotone barrier at
# COLD_MU_INIT instead of its default 0.1. Iterations of that solve, default / 1e-5:
# the demo over (1.5 s, 9 s) at 40, 50, 100, 200, 500 knots 128 / 13, 19 / 12, 19 /
# 14, 23 / 15, 64 / 60; the demo and the five bench tasks over 1.5 x their minimum
# times at 40 knots 24, 18, 19, 19, 20, 14 / 14, 11, 11, 17, 13, 10,
# at 50 knots 20, 16, 20, 19, 20, 15 / 15, 12, 11, 17, 13, 10, at 100 21, 19, 18, 22,
# 21, 17 / 16, 14, 14, 17, 13, 13, at 200 22, 20, 19, 25, 23, 24 / 16, 15, 15, 19, 16,
# 12. Below 40 knots it was worse on the demo (8 knots 46 / 299, 30 knots 18 / 48;
# 10-20 knots erratic either way: 36 / 34, 192 / 28, 57 / 57, 74 / 74 at 10, 12, 16, 20).
# A re-plan after a 2 mm move from the cold plan, fixed durations 1.5 x the minimum
# times, the six tasks: at 100 knots 3, 3, 4, 8, 4, 9 either way, at 200 3, 3, 4, 79, 4,
# 9 / 3, 3, 4, 9, 4, 10; but the demo over (1.5 s, 9 s) at 500 knots 4 / 22, against a
# cold solve of 64 / 60: not above 200 knots.
COLD_MU_INIT = 1e-5
COLD_MU_KNOTS = (40, 200)
# Simple bounds instead of rows (``_simple``) from this many knots per phase: below,
# the intervals are long and the minimum-jerk solve over fixed durations is erratic
# either way (demo, (1.5 s, 9 s), iterations rows / bounds: 10 knots 36 / 48, 12 119 /
# 79, 16 191 / 139, 20 74 / 94, 30 147 / 18), and at 8 knots (the tests' plans) the
# rows converge in 46 where the bounds fail (Restoration_Failed); the problem is small
# there and its cost does not matter.
SIMPLE_MIN_KNOTS = 30
# Parameters p, in this order: the task, the fixed durations and the option values.
PARAMS = (
    ("start_pose", 6),
    ("start_q", 6),
    ("entry", 3),
    ("axis", 3),
    ("e1", 3),
    ("e2", 3),
    ("depth", 1),
    ("durations", 2),
    ("phase_weights", 2),
    ("vmax", 6),
    ("amax", 6),
    ("speed", 1),
    ("jerk_weight", 1),
)
NP = sum(size for _, size in PARAMS)


def _split(p):
    out, i = {}, 0
    for name, size in PARAMS:
        out[name] = p[i : i + size]
        i += size
    return out


class _Rows:
    """Constraint rows of one stage: expressions with their lower and upper bounds."""

    def __init__(self):
        self.expr, self.lb, self.ub = [], [], []

    def add(self, expr, lb, ub):
        size = expr.numel()
        self.expr.append(expr)
        self.lb.append(np.broadcast_to(np.asarray(lb, dtype=float), (size,)).ravel())
        self.ub.append(np.broadcast_to(np.asarray(ub, dtype=float), (size,)).ravel())

    def eq(self, expr):
        self.add(expr, 0.0, 0.0)

    def done(self):
        return casadi.vertcat(*self.expr), np.concatenate(self.lb), np.concatenate(self.ub)


class _Kind:
    """One kind of stage (start, approach, entry, insertion, target) as SX Functions of
    (x, u, p) and the knot's 35 outputs ``k`` (q, limits, tip, axis at the stage's
    pose): its rows and cost, their explicit derivatives, and the chain rule through the
    knot. Every row is linear in k with coefficients that depend on p only (checked),
    so the Lagrangian's Hessian is the explicit one plus P' (sum_r mu_r d2 k_r) P, with
    mu = (dg/dk)' lambda and P the pose's selection from (x, u)."""

    def __init__(self, module, home_dets, options, n, fixed_time, kind, knot_jac_sp):
        self.kind = kind
        self.nu = NU_LAST if kind == "target" else NU
        nxu = NX + self.nu
        x, u = casadi.SX.sym("x", NX), casadi.SX.sym("u", self.nu)
        p, k = casadi.SX.sym("p", NP), casadi.SX.sym("k", compiled.N_OUT)
        g, cost, self.lb, self.ub = _rows(
            module, home_dets, options, n, fixed_time, kind, x, u, p, k
        )
        self.ng = self.lb.size
        xu = casadi.vertcat(x, u)
        dg_dk = casadi.jacobian(g, k)
        if casadi.depends_on(dg_dk, casadi.vertcat(xu, k)):
            raise AssertionError(f"{kind}: a row is not linear in the knot outputs")
        select = casadi.DM(
            casadi.Sparsity.triplet(6, nxu, list(range(6)), list(range(NX, NX + 6))), POSE_SCALE
        )
        jk = casadi.SX.sym("jk", knot_jac_sp)
        jac = casadi.jacobian(g, xu) + casadi.mtimes(casadi.mtimes(dg_dk, jk), select)
        lam, sigma = casadi.SX.sym("lam", self.ng), casadi.SX.sym("sigma")
        hk = casadi.SX.sym("hk", 6, 6)
        lagrangian = sigma * cost + casadi.dot(lam, g)
        hess = casadi.hessian(lagrangian, xu)[0] + casadi.mtimes([select.T, hk, select])
        self.eval = casadi.Function(kind, [x, u, p, k], [g, cost])
        self.jac = casadi.Function(kind + "_jac", [x, u, p, k, jk], [jac])
        self.grad = casadi.Function(kind + "_grad", [x, u, p], [casadi.gradient(cost, xu)])
        self.mu = casadi.Function(kind + "_mu", [x, u, p, lam], [casadi.mtimes(dg_dk.T, lam)])
        self.hess = casadi.Function(kind + "_hess", [x, u, p, k, lam, sigma, hk], [hess])


def _rows(module, home_dets, options, n, fixed_time, kind, x, u, p, k):
    """The path rows of one kind of stage, their bounds and the stage cost."""
    P = _split(p)
    ps, qs = casadi.DM(POSE_SCALE), casadi.DM(ACTUATOR_SCALE)
    q, v, a = x[0:6], x[6:12], x[12:18]
    Ta, Ti, s = x[18], x[19], x[20]
    pose = u[0:6] * ps
    insertion = kind in ("entry", "insertion", "target")
    T = Ti if insertion else Ta
    r = _Rows()
    cost = casadi.SX(0)
    simple = _simple(options, n, fixed_time)
    if kind == "start":
        r.eq(pose - P["start_pose"])
        r.eq(q * qs - P["start_q"])
        r.eq(casadi.vertcat(v, a, s))
        if fixed_time:
            r.eq(casadi.vertcat(Ta, Ti) - P["durations"])
        else:
            r.add(casadi.vertcat(Ta, Ti), 0.1, options.max_duration)
            cost += Ta + Ti
    else:
        end = 6 + limits.N_LIMITS  # k: q, limits, tip, axis (limits.knot_function)
        r.eq(q * qs - k[0:6])
        _limit_rows(r, module, k[6:end], home_dets, options.singularity_margin, simple)
        tip, axis = k[end : end + 3], k[end + 3 : end + 6]
        rel = tip - P["entry"]
        if kind == "entry":
            r.eq(rel)
            r.eq(casadi.vertcat(v, a))
            r.add(casadi.dot(P["axis"], axis), 0.5, np.inf)
        if insertion:
            r.eq(casadi.vertcat(casadi.dot(P["e1"], axis), casadi.dot(P["e2"], axis)))
        if kind in ("insertion", "target"):
            r.eq(casadi.vertcat(casadi.dot(P["e1"], rel), casadi.dot(P["e2"], rel)))
            r.eq(casadi.dot(P["axis"], rel) - s * S_SCALE)
        if kind == "target":
            r.eq(s * S_SCALE - P["depth"])
            r.eq(casadi.vertcat(v, a))
    if simple:
        # the durations as the parameters they equal at every feasible point: the rate
        # rows and the cost are then linear / quadratic in the variables alone
        T = P["durations"][1 if insertion else 0]
    if kind != "target":
        # Rates in normalized time: |v| <= vmax T and |a| <= amax T^2 at the knot, and
        # the velocity's middle Bernstein coefficient on the interval.
        dt = 1.0 / n
        vmax = P["vmax"] / qs * T
        amax = P["amax"] / qs * T**2
        # One two-sided row per rate, over its limit: -1 <= v / (vmax T) <= 1. As two
        # rows v -+ vmax T the inactive ones' slacks grew with T and their barrier
        # pulled the durations up by about mu 72 n / T; here an inactive row (v near
        # 0) hardly depends on T, and the rows and slacks are half as many. Minimum
        # time on the demo: 12+26 -> 12+12 iterations at 50 knots, 14+27 -> 14+14 at
        # 100. T >= 0.1 s at a solution; a trial step through T = 0 evaluates to inf and
        # the solver backtracks.
        rates = [(v, vmax), (v + dt / 2 * a, vmax), (a, amax)]
        if simple:
            rates = rates[1:2]  # the knot values: bounds
        for expr, bound in rates:
            r.add(expr / bound, -1.0, 1.0)
        j, ds = u[6:12], u[12]
        if insertion:
            speed = ds * n - P["speed"] / S_SCALE * T
            if simple:
                r.add(speed, -np.inf, 0.0)
            else:
                r.add(casadi.vertcat(ds, speed), [0.0, -np.inf], [np.inf, 0.0])
        else:
            r.eq(ds)
        smooth = casadi.sumsqr(qs / P["amax"] * j) / n
        if fixed_time:
            cost += P["phase_weights"][1 if insertion else 0] * smooth / T**5
        else:
            cost += P["jerk_weight"] * smooth
    # Minimum time is not scaled by n for FATROP any more: that guarded against the
    # barrier pull of the two-row rate limits (mu 72 n / T; FATROP's durations wandered
    # at 200 knots); with the ratio rows, unscaled, its second step took 12-31
    # iterations on the six bench tasks at 50 knots (scaled 24-133), 13-23 at 100 and
    # 13-26 at 200, converging everywhere.
    g, lb, ub = r.done()
    return g, cost, lb, ub


def _simple(options, n, fixed_time):
    """IPOPT from SIMPLE_MIN_KNOTS on, fixed durations: the strokes and active angles
    (the actuator states' own limits), the knot rates and the needle's no-retraction as
    bounds on the variables (``Staged.simple_bounds``), not rows. IPOPT keeps bounds in
    its barrier without a slack and a row each: at 100 knots 2,400 of the 6,601
    inequality rows are rates, 1,200 strokes and angles, 100 the advance; an iteration
    of minimum jerk 31 -> 24 ms, the same iterations within 1-2 (18 -> 19 on the demo).
    Not for minimum time: there the strokes, angles and advance as bounds (its rates are
    ratio rows anyway) took its second step at 500 knots from 20 to 35-52 iterations on
    four bench tasks (13.5 s CPU on the demo instead of 7.8), the same at 100 and 200."""
    return options.solver == "ipopt" and fixed_time and n >= SIMPLE_MIN_KNOTS


def _limit_rows(r, m, lim, home_dets, margin, simple=False):
    """Strokes, active angles (unless ``simple``: then bounds on q), tilt, S-joint cones
    and singularity margins."""
    if not simple:
        r.add(lim[0:3], m.STROKE_MIN, m.STROKE_MAX)
        r.add(lim[3:6], m.THETA_MIN, m.THETA_MAX)
    r.add(lim[6], m.COS_TILT_LIMIT, np.inf)
    r.add(lim[7:10], m.COS_CONE_LIMIT, np.inf)
    r.add(lim[10:14] * casadi.DM(np.sign(home_dets) / np.abs(home_dets)), margin, np.inf)


def _dynamics(n):
    """x_{k+1} = F(x_k, u_k): the constant-jerk cubic over one normalized interval."""
    x, u = casadi.SX.sym("x", NX), casadi.SX.sym("u", NU)
    dt = 1.0 / n
    q, v, a, j = x[0:6], x[6:12], x[12:18], u[6:12]
    nxt = casadi.vertcat(
        q + dt * v + dt**2 / 2 * a + dt**3 / 6 * j,
        v + dt * a + dt**2 / 2 * j,
        a + dt * j,
        x[18:20],
        x[20] + u[12],
    )
    return casadi.Function("F", [x, u], [nxt])


class Staged:
    """The parametric staged NLP for one (module, knots, fixed/free time, options)."""

    def __init__(self, module, functions, options, n, fixed_time):
        self.module, self.n, self.fixed_time, self.options = module, n, fixed_time, options
        home = np.asarray(module.HOME_POSE, dtype=float)
        home_dets = np.asarray(functions["limit_terms"](pose=home)["dets"]).ravel()
        self.kernels, self.kernel_note = compiled.kernels(module)
        self.sx_kernels = compiled.sx_kernels(module)
        self.nlp_ad = None
        jac_sp = self.kernels["knot_jac"].sparsity_out(0)
        kinds = {
            kind: _Kind(module, home_dets, options, n, fixed_time, kind, jac_sp)
            for kind in ("start", "approach", "entry", "insertion", "target")
        }
        N = 2 * n
        # (kind, first stage, count), in stage order
        self.groups = [
            (kinds["start"], 0, 1),
            (kinds["approach"], 1, n - 1),
            (kinds["entry"], n, 1),
            (kinds["insertion"], n + 1, n - 1),
            (kinds["target"], N, 1),
        ]
        self.nx = [NX] * (N + 1)
        self.nu = [NU] * N + [NU_LAST]
        self.ng = [kind.ng for kind, _, count in self.groups for _ in range(count)]
        self.nw = N * (NX + NU) + NX + NU_LAST
        self.col = np.concatenate([[0], np.cumsum([NX + NU] * N)])  # first column of stage k
        rows = [NX + g if k < N else g for k, g in enumerate(self.ng)]
        self.row = np.concatenate([[0], np.cumsum(rows)])  # first row of stage k
        self.lbg, self.ubg = self._bounds()
        self._build()
        self.solver = self.solver_key = None
        self.solvers = {}
        self.x0 = np.zeros(self.nw)
        self.lam_g0 = self.lam_x0 = None
        self.p = np.zeros(NP)
        self.lbx, self.ubx = np.full(self.nw, -np.inf), np.full(self.nw, np.inf)

    def _bounds(self):
        lb, ub = [], []
        for kind, k0, count in self.groups:
            for k in range(k0, k0 + count):
                if k < 2 * self.n:
                    lb.append(np.zeros(NX))
                    ub.append(np.zeros(NX))
                lb.append(kind.lb)
                ub.append(kind.ub)
        return np.concatenate(lb), np.concatenate(ub)

    def _stage_args(self, w, p):
        """Per group: (x, u, p) columns of its stages, and the knot outputs."""
        N = 2 * self.n
        XU = casadi.reshape(w[: N * (NX + NU)], NX + NU, N)
        X = casadi.horzcat(XU[:NX, :], w[N * (NX + NU) : N * (NX + NU) + NX])
        U = XU[NX:, :]
        u_last = w[N * (NX + NU) + NX :]
        poses = casadi.horzcat(U[0:6, :], u_last[0:6]) * casadi.repmat(
            casadi.DM(POSE_SCALE), 1, N + 1
        )
        args = []
        for kind, k0, count in self.groups:
            cols = slice(k0, k0 + count)
            u = u_last if kind.kind == "target" else U[:, cols]
            args.append((X[:, cols], u, casadi.repmat(p, 1, count)))
        return X, U, poses, args

    def _build(self):
        """f, g and the custom derivatives (grad_f, jac_g, hess_lag) as MX Functions of
        mapped stage Functions and the mapped compiled knot kernels. The derivatives
        given to a solver are these Functions: IPOPT's through its options, FATROP's
        (its signatures and names) through the solver's function cache."""
        w, p = casadi.MX.sym("w", self.nw), casadi.MX.sym("p", NP)
        lam_f, lam_g = casadi.MX.sym("lam_f"), casadi.MX.sym("lam_g", self.lbg.size)
        values = self._values(w, p, self.kernels)
        cost, g = values["f"], values["g"]
        _, _, poses, args = self._stage_args(w, p)
        K = 2 * self.n + 1
        kout = self.kernels["knot"].map(K)(poses)
        jk = self.kernels["knot_jac"].map(K)(poses)
        grads, jacs, mus, lams = [], [], [], []
        for (kind, k0, count), (x, u, pp) in zip(self.groups, args, strict=True):
            cols = slice(k0, k0 + count)
            grads.append(casadi.vec(_mapped(kind.grad, count)(x, u, pp)))
            jk_cols = jk[:, 6 * k0 : 6 * (k0 + count)]
            jacs.append(_mapped(kind.jac, count)(x, u, pp, kout[:, cols], jk_cols))
            lams.append(self._path_multipliers(lam_g, k0, count, kind.ng))
            mus.append(_mapped(kind.mu, count)(x, u, pp, lams[-1]))
        grad_f = casadi.vertcat(*grads)
        J = self._jacobian(jacs)
        hk = self.kernels["knot_hess"].map(K)(poses, casadi.horzcat(*mus))
        hesses = []
        for (kind, k0, count), (x, u, pp), lam in zip(self.groups, args, lams, strict=True):
            cols = slice(k0, k0 + count)
            sigma = casadi.repmat(lam_f, 1, count)
            hk_cols = hk[:, 6 * k0 : 6 * (k0 + count)]
            hesses.append(_mapped(kind.hess, count)(x, u, pp, kout[:, cols], lam, sigma, hk_cols))
        self.nlp = {"x": w, "p": p, "f": cost, "g": g}
        self.derivatives = {
            # named as the functions FATROP's interface would derive (``_fatrop_compiled``)
            "fatrop": {
                "grad_f": casadi.Function("nlp_grad_f", [w, p], [grad_f], ["x", "p"], ["grad_f_x"]),
                "jac_g": casadi.Function("nlp_jac_g", [w, p], [g, J], ["x", "p"], ["g", "jac_g_x"]),
                "hess_lag": casadi.Function(
                    "nlp_hess_l",
                    [w, p, lam_f, lam_g],
                    [lam_f * grad_f + casadi.mtimes(J.T, lam_g), self._hessian(hesses, False)],
                    ["x", "p", "lam_f", "lam_g"],
                    ["grad_gamma_x", "hess_gamma_x_x"],
                ),
            },
            "ipopt": {
                "grad_f": casadi.Function(
                    "grad_f", [w, p], [cost, grad_f], ["x", "p"], ["f", "grad_f_x"]
                ),
                "jac_g": casadi.Function("jac_g", [w, p], [g, J], ["x", "p"], ["g", "jac_g_x"]),
                "hess_lag": casadi.Function(
                    "hess_lag",
                    [w, p, lam_f, lam_g],
                    [self._hessian(hesses, True)],
                    ["x", "p", "lam_f", "lam_g"],
                    ["triu_hess_gamma_x_x"],
                ),
            },
        }

    def _fatrop_compiled(self, plugin):
        """FATROP over the compiled derivatives. Its interface has no options for
        them, but it derives each of its functions (nlp_grad_f, nlp_jac_g, nlp_hess_l)
        only when the solver's function cache does not hold one of that name, so they
        go in through the ``cache`` option. Per iteration at 100 knots (minimum jerk,
        the demo): 20 ms instead of 40 (the expanded SX NLP in CasADi's virtual machine
        took 21 of them), the same iterations; set-up 1.4 s instead of 17-30 s (no SX
        expansion and differentiation), and that set-up, the interface's block layout,
        is saved to the cache folder (``saved``)."""
        from . import saved

        def build():
            cache = {f.name(): f for f in self.derivatives["fatrop"].values()}
            opts = {**plugin, "cache": cache}
            return casadi.nlpsol("staged", "fatrop", self.nlp, opts)

        opts = self.options
        parts = (
            # the geometry: its generated module (every constant, the home pose whose
            # determinants scale the margins) and the knot library compiled from it
            hashlib.sha256(Path(self.module.__file__).read_bytes()).hexdigest(),
            str(compiled.library(self.module)),
            self.n,
            self.fixed_time,
            opts.singularity_margin,
            opts.max_duration,
            sorted((k, repr(v)) for k, v in plugin.items()),
            self.lbg.tolist(),
            self.ubg.tolist(),
        )
        return saved.solver(parts, build)

    def _ad_nlp(self):
        """The same NLP over the SX knot Function, for a solver that takes only CasADi's
        own derivatives (FATROP: its interface has no custom-derivative options)."""
        if self.nlp_ad is None:
            w, p = casadi.MX.sym("w", self.nw), casadi.MX.sym("p", NP)
            self.nlp_ad = {"x": w, "p": p, **self._values(w, p, self.sx_kernels)}
        return self.nlp_ad

    def _values(self, w, p, kernels):
        """f and g (interleaved stage by stage: gap rows, then path rows)."""
        N = 2 * self.n
        X, U, poses, args = self._stage_args(w, p)
        kout = kernels["knot"].map(N + 1)(poses)
        gap = X[:, 1:] - _dynamics(self.n).map(N)(X[:, :N], U)
        g_parts, cost = [], 0
        for (kind, k0, count), (x, u, pp) in zip(self.groups, args, strict=True):
            cols = slice(k0, k0 + count)
            path, c = _mapped(kind.eval, count)(x, u, pp, kout[:, cols])
            g_parts.append(casadi.vec(casadi.vertcat(gap[:, cols], path) if k0 < N else path))
            cost += casadi.sum2(c)
        return {"f": cost, "g": casadi.vertcat(*g_parts)}

    def _path_multipliers(self, lam_g, k0, count, ng):
        """The multipliers of the path rows of stages k0..k0+count-1 (ng x count)."""
        r0 = int(self.row[k0])
        if k0 == 2 * self.n:
            return lam_g[r0 : r0 + ng]
        block = casadi.reshape(lam_g[r0 : r0 + count * (NX + ng)], NX + ng, count)
        return block[NX:, :]

    def _jacobian(self, jacs):
        """The constraint Jacobian from the stage blocks (gap rows: constant -[A B] and
        +I), one permutation of the nonzeros into the global column-major order."""
        N = 2 * self.n
        x, u = casadi.SX.sym("x", NX), casadi.SX.sym("u", NU)
        AB = casadi.evalf(casadi.jacobian(_dynamics(self.n)(x, u), casadi.vertcat(x, u)))
        ab_r, ab_c = AB.sparsity().get_triplet()
        ab_v = -np.asarray(AB.nonzeros())
        rows, cols, values = [], [], []
        for k in range(N):
            rows += [self.row[k] + np.asarray(ab_r), self.row[k] + np.arange(NX)]
            cols += [self.col[k] + np.asarray(ab_c), self.col[k + 1] + np.arange(NX)]
            values += [ab_v, np.ones(NX)]
        sources = [casadi.DM(np.concatenate(values))]
        for (kind, k0, count), jm in zip(self.groups, jacs, strict=True):
            r, c = kind.jac.sparsity_out(0).get_triplet()
            for k in range(k0, k0 + count):
                off = self.row[k] + (NX if k < N else 0)
                rows.append(off + np.asarray(r))
                cols.append(self.col[k] + np.asarray(c))
            sources.append(jm.nz[:])
        return _assemble(self.lbg.size, self.nw, rows, cols, sources)

    def _hessian(self, hesses, upper):
        """The block-diagonal Lagrangian Hessian (full, or its upper triangle)."""
        rows, cols, sources = [], [], []
        for (kind, k0, count), hm in zip(self.groups, hesses, strict=True):
            r, c = kind.hess.sparsity_out(0).get_triplet()
            for k in range(k0, k0 + count):
                rows.append(self.col[k] + np.asarray(r))
                cols.append(self.col[k] + np.asarray(c))
            sources.append(hm.nz[:])
        return _assemble(self.nw, self.nw, rows, cols, sources, upper)

    def structure(self):
        """FATROP's manual structure options."""
        return {
            "structure_detection": "manual",
            "N": 2 * self.n,
            "nx": self.nx,
            "nu": self.nu,
            "ng": self.ng,
        }

    def configure(
        self, solver, tolerance, max_iter, verbose, extra, expand=False, warm=False, rough=False
    ):
        """Create the solver (once per problem and option set; kept, so that cold plans
        and re-plans, ``warm``, do not rebuild each other's). ``rough``: IPOPT solves
        to ROUGH_IPOPT (a start point for minimum time, not a plan)."""
        if solver == "fatrop":
            # both are IPOPT options only: one FATROP solver (and one set-up, or one
            # load of the saved solver) serves cold plans and re-plans alike
            warm = rough = False
        key = (
            solver,
            tolerance,
            max_iter,
            verbose,
            tuple(sorted(extra.items())),
            expand,
            warm,
            rough,
        )
        if self.solver_key == key:
            return
        if key in self.solvers:
            self.solver, self.solver_key = self.solvers[key], key
            return
        plugin = {
            "print_time": False,
            "record_time": True,
            "calc_lam_p": False,
            "calc_lam_x": False,
        }
        if solver == "fatrop":
            plugin.update(self.structure())
            inner = {
                "print_level": 5 if verbose else 0,
                "tol": tolerance,
                "constr_viol_tol": 1e-8,
                "max_iter": max_iter,
            }
            if not self.fixed_time:  # always warm-started: a small barrier keeps it near
                inner["mu_init"] = 1e-3
                # FATROP reaches the minimum time in about 30 iterations, then crawls on
                # the constraint violation (1e-7 -> 1e-8 took 220 of 247 iterations at 100
                # knots, full steps along the nearly flat free roll); 1e-6 mm / rad is
                # far below anything the replay or a drive resolves
                inner["constr_viol_tol"] = 1e-6
            inner.update(extra)
            plugin["fatrop"] = inner
            if self.kernel_note:  # no compiled kernels: CasADi's AD of the SX NLP
                plugin["expand"] = expand
                self.solver = casadi.nlpsol("staged", "fatrop", self._ad_nlp(), plugin)
            else:
                self.solver = self._fatrop_compiled(plugin)
        else:
            inner = {
                "print_level": 5 if verbose else 0,
                "sb": "yes",
                "tol": tolerance,
                # 1e-7 in the scaled units (1e-6 mm, 1e-8 rad). At 1e-10 the solves ended
                # in a creep: full steps of 1e-2 along a nearly flat direction, each
                # leaving a curvature violation of 1e-8 that the next one cut by a few
                # percent (minimum jerk at 50 knots on the demo: 134 iterations to the
                # acceptable level, 17 with 1e-7; at 100 knots 21 -> 19)
                "constr_viol_tol": 1e-7,
                "max_iter": max_iter,
                # Fixed durations (minimum jerk): the monotone barrier from IPOPT's default
                # mu_init 0.1. The adaptive one dropped mu to 1e-11 within 20 iterations
                # while the dual infeasibility was still O(1), then crept with delta_w
                # 0.1-4 and second-order corrections (239 iterations at 100 knots on the
                # demo, 21 monotone, to the same optimum 3.41843).
                "mu_strategy": "monotone" if self.fixed_time else "adaptive",
                # MUMPS's own row/column scalings (its defaults) of this KKT matrix (barrier
                # terms up to 1e10 beside O(1) kinematics) spoil its inertia count: IPOPT
                # then regularizes with delta_w up to 1e8 and crawls (minimum jerk at 50
                # knots: 453 iterations, 470 ms each, against 16 and 30 ms without them)
                "mumps_scaling": 0,
                "mumps_permuting_scaling": 0,
                # approximate minimum fill: 2 x less factorization time than MUMPS's
                # automatic choice at 200 knots (which picks METIS there)
                "mumps_pivot_order": 2,
            }
            if warm:  # a re-plan: from the previous solution and its multipliers
                inner.update(WARM_IPOPT[self.fixed_time])
            elif self.fixed_time and not rough and self._cold_mu():
                if "mu_strategy" not in extra:  # not the retry with the other barrier
                    inner["mu_init"] = COLD_MU_INIT
            elif not self.fixed_time:
                inner.update(TIME_IPOPT)
            if rough:
                inner.update(ROUGH_IPOPT)
            inner.update(extra)
            plugin["ipopt"] = inner
            plugin.update(self.derivatives["ipopt"])
            self.solver = casadi.nlpsol("staged", "ipopt", self.nlp, plugin)
        self.solver_key = key
        self.solvers[key] = self.solver

    def _cold_mu(self):
        return COLD_MU_KNOTS[0] <= self.n <= COLD_MU_KNOTS[1]

    def set_task(self, task, start_pose, start_q, durations, options, normalized=False):
        """The parameters of a task. ``normalized``: minimum jerk weighs each phase's
        jerk in its own normalized time (weights T^5: the integral of |d3q/dtau3|^2),
        not in seconds. Only the start point of minimum time is solved so: in seconds
        the insertion's jerk (T_i 6-9 s) weighs (T_i / T_a)^5, about 1e4, times less
        than the approach's, IPOPT's reduced Hessian there is nearly singular and it
        crept with a large regularization (87 and 355 iterations at 50 knots on two
        tasks; 15 and 15 normalized)."""
        e1, e2 = task.normals()
        weights = (1.0, 1.0)
        if normalized and durations is not None:
            weights = tuple(float(t) ** 5 for t in durations)
        values = {
            "start_pose": start_pose,
            "start_q": start_q,
            "entry": task.entry,
            "axis": task.axis,
            "e1": e1,
            "e2": e2,
            "depth": task.depth,
            "durations": durations if durations is not None else (1.0, 1.0),
            "phase_weights": weights,
            "vmax": options.velocity_limits(),
            "amax": options.acceleration_limits(),
            "speed": options.insertion_speed,
            "jerk_weight": options.jerk_weight,
        }
        self.p = np.concatenate([np.ravel(values[name]) for name, _ in PARAMS]).astype(float)
        self.lbx, self.ubx = self.simple_bounds(durations, options)

    def simple_bounds(self, durations, options):
        """lbx, ubx: where ``_simple``, the strokes and active angles at every knot but
        the start (q = IK(pose) there), the needle's advance steps >= 0 and |v| <= vmax T,
        |a| <= amax T^2 at every knot but the target; else infinite."""
        lbx, ubx = np.full(self.nw, -np.inf), np.full(self.nw, np.inf)
        if not _simple(self.options, self.n, self.fixed_time):
            return lbx, ubx
        n, N, m = self.n, 2 * self.n, self.module
        vmax = options.velocity_limits() / ACTUATOR_SCALE
        amax = options.acceleration_limits() / ACTUATOR_SCALE
        q_lb = np.concatenate([np.broadcast_to(m.STROKE_MIN, 3), np.broadcast_to(m.THETA_MIN, 3)])
        q_ub = np.concatenate([np.broadcast_to(m.STROKE_MAX, 3), np.broadcast_to(m.THETA_MAX, 3)])
        for k in range(1, N + 1):
            c = int(self.col[k])
            lbx[c : c + 6], ubx[c : c + 6] = q_lb / ACTUATOR_SCALE, q_ub / ACTUATOR_SCALE
        for k in range(N):
            c = int(self.col[k])
            if k >= n:
                lbx[c + NX + 12] = 0.0
            T = float(durations[0 if k < n else 1])
            lbx[c + 6 : c + 12], ubx[c + 6 : c + 12] = -vmax * T, vmax * T
            lbx[c + 12 : c + 18], ubx[c + 12 : c + 18] = -amax * T**2, amax * T**2
        return lbx, ubx

    def guess(self, robot, task, start_pose, x_entry, x_target, durations):
        """Minimum-jerk blends of the poses; actuator rates from their IK."""
        n = self.n
        tau = np.linspace(0.0, 1.0, n + 1)
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        blends = [
            start_pose[:, None] + (x_entry - start_pose)[:, None] * s,
            x_entry[:, None] + (x_target - x_entry)[:, None] * s,
        ]
        X = np.zeros((NX, 2 * n + 1))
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
        X[20, n:] = task.progress(robot.needle_tip((P[:, n:] * POSE_SCALE[:, None]).T)) / S_SCALE
        self.initial(X, P, J)

    def initial(self, X, P, J=None, lam_g=None, lam_x=None):
        """Set the states X (NX, 2n+1), the scaled poses P (6, 2n+1) and the jerks J
        (6, 2n; default: those that reach each next acceleration)."""
        N = 2 * self.n
        if J is None:
            J = np.diff(X[12:18], axis=1) * self.n
        ds = np.diff(X[20])
        U = np.vstack([P[:, :N], J, ds[None]])
        XU = np.vstack([X[:, :N], U])
        self.x0 = np.concatenate([XU.ravel(order="F"), X[:, N], P[:, N]])
        self.lam_g0, self.lam_x0 = lam_g, lam_x

    def solve(self):
        """Solve from the current initial point; (ok, solution dict)."""
        args = {"x0": self.x0, "p": self.p, "lbg": self.lbg, "ubg": self.ubg}
        args.update(lbx=self.lbx, ubx=self.ubx)
        if self.lam_g0 is not None:
            args["lam_g0"] = self.lam_g0
        if self.lam_x0 is not None:
            args["lam_x0"] = self.lam_x0
        sol = self.solver(**args)
        return self.solver.stats(), sol

    def read(self, sol):
        """States (NX, 2n+1), controls (NU, 2n), scaled poses (6, 2n+1)."""
        N = 2 * self.n
        w = np.asarray(sol["x"]).ravel()
        XU = w[: N * (NX + NU)].reshape(NX + NU, N, order="F")
        X = np.column_stack([XU[:NX], w[N * (NX + NU) : N * (NX + NU) + NX]])
        U = XU[NX:]
        P = np.column_stack([U[0:6], w[N * (NX + NU) + NX :]])
        return X, U, P


def _mapped(f, count):
    return f if count == 1 else f.map(count)


def _assemble(nrow, ncol, rows, cols, sources, upper=False):
    """A sparse MX from nonzero sources (MX or DM vectors, in order) and their (row, col)."""
    rows, cols = np.concatenate(rows).astype(int), np.concatenate(cols).astype(int)
    nz = casadi.vertcat(*sources)
    keep = np.flatnonzero(rows <= cols) if upper else np.arange(rows.size)
    order = keep[np.lexsort((rows[keep], cols[keep]))]
    sp = casadi.Sparsity.triplet(nrow, ncol, rows[order].tolist(), cols[order].tolist())
    if sp.nnz() != order.size:
        raise AssertionError("overlapping blocks in the assembly")
    return casadi.MX(sp, nz[order.tolist()])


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
