"""Kinematic calibration: nonlinear least squares on the derived model, and pose design.

The fit uses ``scipy.optimize.least_squares`` (trust-region reflective): the problem is
small (tens of parameters, hundreds of residuals), unconstrained and smooth, and it
takes our analytic Jacobian; IPOPT would add nothing here. The candidate geometry's FK
is solved at each evaluation by Newton on the 12 loop closures (``Model.fk``),
warm-started from the nominal robot's FK at the same encoder readings.

Unidentifiable parameter combinations (the right singular vectors of negligible
singular values of the scaled Jacobian at the start) are held at nominal: the fit
moves the parameters only inside the identifiable subspace.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .identify import RCOND, describe_null, svd_metrics
from .model import L_C, CalibrationError, CalibrationFailure, Model

TRACKER_NAMES = ("tracker_rx", "tracker_ry", "tracker_rz", "tracker_x", "tracker_y", "tracker_z")


def _skew(v):
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    o = np.zeros_like(x)
    return np.stack(
        [np.stack([o, -z, y], -1), np.stack([z, o, -x], -1), np.stack([-y, x, o], -1)], -2
    )


def _rotvec(w):
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(w).as_matrix()


def _left_jacobian(w):
    th = np.linalg.norm(w)
    k = _skew(w)
    if th < 1e-8:
        return np.eye(3) + 0.5 * k
    return np.eye(3) + (1 - np.cos(th)) / th**2 * k + (th - np.sin(th)) / th**3 * (k @ k)


def kabsch(src, dst):
    """(R, t) minimising sum |R src + t - dst|^2 (rows are points)."""
    cs, cd = src.mean(0), dst.mean(0)
    h = (src - cs).T @ (dst - cd)
    u, _, vt = np.linalg.svd(h)
    dmat = np.diag([1.0, 1.0, np.sign(np.linalg.det(vt.T @ u.T))])
    r = vt.T @ dmat @ u.T
    return r, cd - r @ cs


@dataclass
class Problem:
    """The residual and Jacobian of one calibration problem (rows ``idx`` of the data)."""

    model: Model
    x_nom: np.ndarray
    q: np.ndarray
    tip: np.ndarray
    axis: np.ndarray | None
    tracker: bool
    r0: np.ndarray = field(default_factory=lambda: np.eye(3))
    t0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    # rows (indices into this problem) whose FK failed at some trial parameters
    failed_rows: set = field(default_factory=set)

    @property
    def n(self):
        return self.model.n + (6 if self.tracker else 0)

    @property
    def names(self):
        return self.model.names + (list(TRACKER_NAMES) if self.tracker else [])

    @property
    def scales(self):
        tr = [1.0 / L_C] * 3 + [1.0] * 3 if self.tracker else []
        return np.r_[self.model.scales, tr]

    def split(self, theta):
        p = theta[: self.model.n]
        if not self.tracker:
            return p, np.eye(3), np.zeros(3), np.zeros(3)
        w = theta[self.model.n : self.model.n + 3]
        return p, _rotvec(w) @ self.r0, self.t0 + theta[self.model.n + 3 :], w

    def measured(self, theta):
        """Measurements mapped into {s}: tip (N, 3), axis (N, 3) or None."""
        _, r, t, _ = self.split(theta)
        tip = self.tip @ r.T + t
        axis = None if self.axis is None else self.axis @ r.T
        return tip, axis

    def residual_parts(self, theta, x=None):
        p = theta[: self.model.n]
        x = self.model.fk(self.x_nom, self.q, p) if x is None else x
        tool = self.model.tool(x, self.q, p)
        tip, axis = self.measured(theta)
        rt = tool[:, :3] - tip
        ra = None if axis is None else L_C * (tool[:, 3:] - axis)
        return x, rt, ra

    def residual(self, theta, failed=None):
        """The residual vector; ``failed`` (a float) is returned in every entry where
        the candidate's FK does not converge (so a trial step there is rejected)."""
        try:
            _, rt, ra = self.residual_parts(theta)
        except CalibrationFailure as e:
            if failed is None:
                raise
            self.failed_rows.update(e.rows)
            return np.full(len(self.q) * (3 if self.axis is None else 6), failed)
        return np.concatenate([rt.ravel(), [] if ra is None else ra.ravel()])

    def jacobian(self, theta, gauge=False):
        """d residual / d theta. gauge: the tracker columns at the model's tool instead of
        the measured one, so that the turn of the whole robot about z_s that the tracker
        takes back is an exact null direction (at the measured tool it shows through the
        residual, skew(z_s) r, and the SVD would call it identifiable: it is not, the cost
        is flat along it, and the fit would pick it by the noise)."""
        p = theta[: self.model.n]
        x = self.model.fk(self.x_nom, self.q, p)
        j = self.model.jacobian(x, self.q, p)  # (N, 6, n)
        jt, ja = j[:, :3], L_C * j[:, 3:]
        if self.tracker:
            _, r, _, w = self.split(theta)
            jl = _left_jacobian(w)
            m_tip, m_axis = self.tip @ r.T, None if self.axis is None else self.axis @ r.T
            if gauge:
                tool = self.model.tool(x, self.q, p)
                m_tip, m_axis = tool[:, :3], None if self.axis is None else tool[:, 3:]
            tt = np.concatenate(
                [_skew(m_tip) @ jl, np.broadcast_to(-np.eye(3), (len(m_tip), 3, 3))], -1
            )
            jt = np.concatenate([jt, tt], -1)
            if m_axis is not None:
                ta = np.concatenate([L_C * _skew(m_axis) @ jl, np.zeros((len(m_axis), 3, 3))], -1)
                ja = np.concatenate([ja, ta], -1)
        rows = [jt.reshape(-1, self.n)]
        if self.axis is not None:
            rows.append(ja.reshape(-1, self.n))
        return np.concatenate(rows)


def _errors(rt):
    e = np.linalg.norm(rt, axis=1)
    return {
        "rms_mm": float(np.sqrt(np.mean(e**2))) if e.size else float("nan"),
        "max_mm": float(e.max()) if e.size else float("nan"),
    }


@dataclass
class Calibration:
    problem: Problem
    theta: np.ndarray
    start: dict
    final: dict
    held: list
    std: np.ndarray
    sigma_noise: float
    per_pose_before: np.ndarray
    per_pose_after: np.ndarray
    fit_rows: np.ndarray
    holdout_rows: np.ndarray
    dropped_rows: np.ndarray  # rows the fitted geometry cannot assemble: left out
    errors: dict
    nfev: int
    message: str


MAX_REFITS = 3  # rounds of leaving out rows that break the fit (each costs two fits)


@dataclass
class _Fit:
    start: dict  # SVD metrics at nominal
    basis: np.ndarray  # (n, rank) identifiable subspace, scaled units
    sol: object  # scipy's OptimizeResult
    theta: np.ndarray


def _fit(pr, theta_start, rcond):
    """Least squares of ``pr`` inside its identifiable subspace (at nominal), from theta_start."""
    from scipy.optimize import least_squares

    scales = pr.scales
    start = svd_metrics(pr.jacobian(np.zeros(pr.n), gauge=True) * scales, rcond)
    rank = start["rank"]
    n_res = len(pr.q) * (3 if pr.axis is None else 6)
    if n_res < rank or rank == 0:
        raise CalibrationError(
            f"{len(pr.q)} fitted poses give {n_res} residuals, fewer than the "
            f"{rank} identifiable parameters"
        )
    basis = start["identifiable_basis"]

    def theta_of(z):
        return scales * (basis @ z)

    sol = least_squares(
        lambda z: pr.residual(theta_of(z), failed=1e6),
        basis.T @ (theta_start / scales),
        jac=lambda z: pr.jacobian(theta_of(z)) * scales @ basis,
        method="trf",
        x_scale=1.0,
        xtol=1e-12,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=200,
    )
    return _Fit(start, basis, sol, theta_of(sol.x))


def _failing(pr, theta):
    """Rows (indices into pr) whose FK fails at parameters theta."""
    try:
        pr.residual_parts(theta)
    except CalibrationFailure as e:
        return set(e.rows)
    return set()


def calibrate(model, robot, q, tip, axis=None, tracker=False, rcond=RCOND, holdout=None):
    """Identify the parameters from encoder readings q (N, 6) and measured tips (N, 3).

    holdout: indices of rows kept out of the fit and only evaluated. Returns a
    :class:`Calibration`; the parameter vector ``theta`` holds the changes from nominal
    (mm, rad) in the order of ``problem.names``. Rows the fitted geometry cannot
    assemble (``dropped_rows``) are left out and reported, not fitted.
    """
    q = np.asarray(q, float)
    n_rows = len(q)
    hold = np.zeros(n_rows, bool)
    if holdout is not None:
        hold[np.asarray(holdout, int)] = True
    fit_rows, hold_rows = np.flatnonzero(~hold), np.flatnonzero(hold)
    x_nom = model.start(robot, q)

    def problem(rows, r0=None, t0=None):
        return Problem(
            model,
            x_nom[rows],
            q[rows],
            tip[rows],
            None if axis is None else axis[rows],
            tracker,
            np.eye(3) if r0 is None else r0,
            np.zeros(3) if t0 is None else t0,
        )

    pr = problem(fit_rows)
    if tracker:
        if len(fit_rows) < 3:
            raise CalibrationError("--tracker-frame needs at least 3 fitted poses")
        nominal_tip = model.tool(pr.x_nom, pr.q, np.zeros(model.n))[:, :3]
        pr.r0, pr.t0 = kabsch(pr.tip, nominal_tip)
    theta, dropped = np.zeros(pr.n), np.zeros(0, int)
    fit = _fit(pr, theta, rcond)
    readmitted = np.zeros(0, int)
    for _ in range(MAX_REFITS):
        if not pr.failed_rows:
            break
        # Rows that broke a trial step: fit without them; keep out the ones the other
        # rows' best geometry cannot assemble (their measured assembly lies past a fold
        # of the FK), re-admit the rest and refit all from there. A row re-admitted once
        # that breaks the refit again is kept out too: whether the rest's geometry just
        # assembles it is decided on the fold itself (by rounding, 1e-15 in its start).
        active = fit_rows
        suspects = active[sorted(pr.failed_rows)]
        rest = np.setdiff1d(active, suspects)
        rest_fit = _fit(problem(rest, pr.r0, pr.t0), fit.theta, rcond)
        lost = suspects[sorted(_failing(problem(suspects, pr.r0, pr.t0), rest_fit.theta))]
        lost = np.union1d(lost, np.intersect1d(suspects, readmitted)).astype(int)
        readmitted = np.union1d(readmitted, np.setdiff1d(suspects, lost)).astype(int)
        dropped = np.union1d(dropped, lost)
        fit_rows = np.setdiff1d(active, lost)
        pr = problem(fit_rows, pr.r0, pr.t0)
        fit = _fit(pr, rest_fit.theta, rcond)
    start, basis, sol, theta = fit.start, fit.basis, fit.sol, fit.theta
    n_res = len(fit_rows) * (3 if axis is None else 6)
    rank = start["rank"]
    scales = pr.scales
    theta0 = np.zeros(pr.n)
    if hold_rows.size:  # held-out rows the fitted geometry cannot assemble: reported too
        lost = hold_rows[sorted(_failing(problem(hold_rows, pr.r0, pr.t0), theta))]
        dropped, hold_rows = np.union1d(dropped, lost), np.setdiff1d(hold_rows, lost)
    final = svd_metrics(pr.jacobian(theta, gauge=True) * scales, rcond)
    # the held subspace is the start's; the uncertainty is inside the fitted subspace
    js = pr.jacobian(theta) * scales @ basis
    dof = max(n_res - rank, 1)
    sigma = float(np.sqrt(np.sum(sol.fun**2) / dof))
    cov_z = sigma**2 * np.linalg.pinv(js.T @ js)
    std = scales * np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", basis, cov_z, basis), 0.0))
    held = describe_null(start["null_basis"], pr.names)

    _, rt0, _ = pr.residual_parts(theta0)
    _, rt1, _ = pr.residual_parts(theta)
    errors = {"fit_before": _errors(rt0), "fit_after": _errors(rt1)}
    before = np.full(n_rows, np.nan)
    after = np.full(n_rows, np.nan)
    before[fit_rows] = np.linalg.norm(rt0, axis=1)
    after[fit_rows] = np.linalg.norm(rt1, axis=1)
    if hold_rows.size:
        ph = problem(hold_rows, pr.r0, pr.t0)
        _, h0, _ = ph.residual_parts(theta0)
        _, h1, _ = ph.residual_parts(theta)
        errors["holdout_before"], errors["holdout_after"] = _errors(h0), _errors(h1)
        before[hold_rows] = np.linalg.norm(h0, axis=1)
        after[hold_rows] = np.linalg.norm(h1, axis=1)
    return Calibration(
        problem=pr,
        theta=theta,
        start=start,
        final=final,
        held=held,
        std=std,
        sigma_noise=sigma,
        per_pose_before=before,
        per_pose_after=after,
        fit_rows=fit_rows,
        holdout_rows=hold_rows,
        dropped_rows=dropped.astype(int),
        errors=errors,
        nfev=int(sol.nfev),
        message=str(sol.message),
    )


# ----------------------------------------------------------------------- pose design


def pose_jacobians(model, robot, q, with_axis=False, tracker=False):
    """Scaled identification Jacobian blocks (K, rows, n) at the nominal geometry."""
    x = model.start(robot, q)
    pr = Problem(
        model,
        x,
        q,
        model.tool(x, q, np.zeros(model.n))[:, :3],
        model.tool(x, q, np.zeros(model.n))[:, 3:] if with_axis else None,
        tracker,
    )
    j = pr.jacobian(np.zeros(pr.n)) * pr.scales
    k = len(q)
    if with_axis:
        return np.concatenate([j[: 3 * k].reshape(k, 3, -1), j[3 * k :].reshape(k, 3, -1)], 1), pr
    return j.reshape(k, 3, -1), pr


def _logdet(a):
    sign, val = np.linalg.slogdet(a)
    return np.where(sign > 0, val, -np.inf)


def exchange_design(blocks, n, rng, passes=20):
    """Indices of n of the K blocks (K, r, L) maximising det(sum B^T B) (Fedorov exchange).

    det(sum B^T B) is the square of the product of the singular values, so this maximises
    O1 for a fixed number of poses. Starts from a random subset; each pass swaps every
    chosen pose for the candidate that raises the determinant most (matrix determinant
    lemma: det(A + B^T B) = det(A) det(I + B A^-1 B^T)).
    """
    k, r, dim = blocks.shape
    if n * r < dim:
        raise CalibrationError(
            f"{n} poses give {n * r} rows, fewer than the {dim} identifiable parameters"
        )
    if n > k:
        raise CalibrationError(f"asked for {n} poses but only {k} candidates were drawn")
    chosen = list(rng.choice(k, size=n, replace=False))
    info = np.einsum("kri,krj->kij", blocks, blocks)
    ridge = 1e-12 * np.trace(info.sum(0)) / dim * np.eye(dim)
    a = info[chosen].sum(0)
    for _ in range(passes):
        changed = False
        for pos in range(n):
            a_minus = a - info[chosen[pos]] + ridge
            ainv = np.linalg.inv(a_minus)
            m = np.eye(r) + np.einsum("kri,ij,ksj->krs", blocks, ainv, blocks)
            score = _logdet(m)
            score[chosen] = -np.inf
            best = int(np.argmax(score))
            cur = _logdet((np.eye(r) + blocks[chosen[pos]] @ ainv @ blocks[chosen[pos]].T)[None])[0]
            if score[best] > cur + 1e-9:
                a = a - info[chosen[pos]] + info[best]
                chosen[pos] = best
                changed = True
        if not changed:
            break
    return np.array(chosen)


# Candidates whose tip moves more than this many times the candidates' median per unit
# parameter change (the largest singular value of the pose's scaled identification
# Jacobian) are left out of the design: they lie near a fold of the FK, where a robot
# built off by tenths of a millimetre may not assemble at all, and O1 favours them. On
# the default geometry (1,200 candidates, two perturbed robots, docs/calibration.md) all
# 48 poses that the 0.2 mm / 0.2 deg robots could not reach were above 2.5 times the
# median; the cap of 2 leaves out 10 % of the reachable ones too.
SENSITIVITY_CAP = 2.0


def sensitivity(blocks, n_params):
    """Per pose, the largest singular value of its tip rows in the robot's parameters."""
    return np.linalg.norm(blocks[:, :3, :n_params], ord=2, axis=(1, 2))


def suggest_poses(
    model,
    robot,
    n,
    rng,
    candidates=2000,
    with_axis=False,
    tracker=False,
    rcond=RCOND,
    max_sensitivity=SENSITIVITY_CAP,
):
    """n poses inside every limit maximising O1; returns (poses, q, report dict).

    max_sensitivity: candidates above this many times the median sensitivity are left
    out (``SENSITIVITY_CAP``); None keeps all.
    """
    from kinegen.reference import sample_poses

    if n < 1:
        raise CalibrationError(f"--suggest-poses must be a positive number of poses, got {n}")
    poses = sample_poses(robot, max(candidates, n), rng)
    q = robot.ik(poses)
    blocks, pr = pose_jacobians(model, robot, q, with_axis, tracker)
    sens = sensitivity(blocks, model.n)
    cap = np.inf if max_sensitivity is None else max_sensitivity * float(np.median(sens))
    keep = sens <= cap
    if keep.sum() < n:
        raise CalibrationError(
            f"asked for {n} poses but only {int(keep.sum())} of the {len(q)} candidates are "
            f"away from the FK's folds (sensitivity <= {cap:.3g}): draw more candidates"
        )
    poses, q, blocks = poses[keep], q[keep], blocks[keep]
    whole = svd_metrics(blocks.reshape(-1, blocks.shape[-1]), rcond)
    basis = whole["identifiable_basis"]
    reduced = blocks @ basis
    chosen = exchange_design(reduced, n, rng)
    random_rows = rng.choice(len(q), size=n, replace=False)

    def metrics(rows):
        m = svd_metrics(blocks[rows].reshape(-1, blocks.shape[-1]), rcond)
        return {k: m[k] for k in ("rows", "parameters", "rank", "condition_number", "O1", "O4")}

    report = {
        "candidates": int(keep.size),
        "left_out_near_folds": int((~keep).sum()),
        "sensitivity_cap": float(cap),
        "structurally_identifiable": whole["rank"],
        "parameters": pr.names,
        "unidentifiable": [c["text"] for c in describe_null(whole["null_basis"], pr.names)],
        "suggested": metrics(chosen),
        "random": metrics(random_rows),
    }
    return poses[chosen], q[chosen], report
