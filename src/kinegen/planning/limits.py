"""The robot's limits as named constraint groups over a set of poses.

Every group is one limit of one joint or leg ("stroke of d_2", "S-joint cone of leg
3", ...). ``apply`` adds the groups to an Opti problem either hard or elastic: elastic,
each group gets one slack (shared by all knots) whose size is what the limit would have
to give; that is how the planner names the limit that binds when no plan exists.

Only the limits that bind in practice are NLP constraints (strokes, active angles,
tilt, S-joint cones, singularity margins); the reach and working-mode conditions are
checked on the solution with the NumPy module's full status (``verify`` in solve.py),
which keeps the NLP small.
"""

import math
from dataclasses import dataclass
from functools import lru_cache

import casadi
import numpy as np

ACTUATORS = ("d_1", "d_2", "d_3", "theta_11", "theta_21", "theta_31")
DETS = ("bottom type II", "bottom type I", "top type II", "top type I")
# Rows of knot()'s "limits": d 3, theta1 3, cos_tilt 1, cos_cone 3, dets 4, and the
# reach terms disc 3, k1 3, k2 3 (the sqrt and acos arguments of the IK).
N_LIMITS = 23
EPS = 1e-6


@dataclass
class Group:
    """lb f <= expr <= ub f for every column of expr (a 1 x n row)."""

    name: str
    expr: object
    lb: float
    ub: float
    unit: str  # unit of the slack; "cos" slacks are reported as angles
    scale: float  # a typical size of the slack, to weigh slacks against each other
    factor: object = 1.0  # rates in normalized time: f = T^k
    slack: object = None

    def describe(self, excess):
        """A sentence: how far the limit would have to move."""
        if self.unit == "cos":
            need = max(-1.0, min(1.0, self.lb - excess))
            return (
                f"{self.name} binds: needs {math.degrees(math.acos(need)):.2f} deg, "
                f"limit {math.degrees(math.acos(self.lb)):.2f} deg"
            )
        return f"{self.name} binds: exceeded by {excess:.4g} {self.unit}"


@lru_cache(maxsize=4)
def knot_function(module):
    """pose (6) -> q (6), limits (14), tip (3), axis (3): one SX graph per knot, so the
    IK shared by the actuators and the limits is evaluated once."""
    pose = casadi.SX.sym("pose", 6)
    lt = module.limit_terms_expr(pose)
    t_sc, tip = module.robot_transform(pose)
    lim = casadi.vertcat(
        lt["d"],
        lt["theta1"],
        lt["cos_tilt"],
        lt["cos_cone"],
        lt["dets"],
        lt["disc"],
        lt["k1"],
        lt["k2"],
    )
    if lim.numel() != N_LIMITS:
        raise AssertionError(f"knot limits: {lim.numel()} rows, expected {N_LIMITS}")
    return casadi.Function(
        "knot",
        [pose],
        [casadi.vertcat(lt["d"], lt["theta1"]), lim, tip, t_sc[0:3, 2]],
        ["pose"],
        ["q", "limits", "tip", "axis"],
    )


def pose_groups(module, lim, home_dets, margin, where, reach=False):
    """Limit groups of the knot limits: strokes, angles, tilt, cones, margins (and with
    ``reach`` the IK's domain: each leg able to close its loop)."""
    groups = []
    if reach:
        for i in range(3):
            groups.append(
                Group(
                    f"rail reach of bottom leg {i + 1}",
                    lim[14 + i, :],
                    EPS,
                    math.inf,
                    "mm^2",
                    100.0,
                )
            )
            for k, row in (("knee", 17), ("S joint", 20)):
                groups.append(
                    Group(
                        f"reach of top leg {i + 1} ({k})",
                        lim[row + i, :],
                        -1 + EPS,
                        1 - EPS,
                        "",
                        0.01,
                    )
                )
    for i in range(3):
        groups.append(
            Group(
                f"stroke of {ACTUATORS[i]}",
                lim[i, :],
                module.STROKE_MIN[i],
                module.STROKE_MAX[i],
                "mm",
                10.0,
            )
        )
    for i in range(3):
        groups.append(
            Group(
                f"active angle {ACTUATORS[3 + i]}",
                lim[3 + i, :],
                module.THETA_MIN,
                module.THETA_MAX,
                "rad",
                0.1,
            )
        )
    groups.append(Group("platform tilt", lim[6, :], module.COS_TILT_LIMIT, math.inf, "cos", 0.01))
    for i in range(3):
        groups.append(
            Group(
                f"S-joint cone of leg {i + 1}",
                lim[7 + i, :],
                module.COS_CONE_LIMIT,
                math.inf,
                "cos",
                0.01,
            )
        )
    for j, name in enumerate(DETS):
        ratio = lim[10 + j, :] * (np.sign(home_dets[j]) / abs(home_dets[j]))
        groups.append(
            Group(
                f"singularity margin ({name} determinant)",
                ratio,
                margin,
                math.inf,
                "of its home value",
                0.01,
            )
        )
    for g in groups:
        g.name = f"{where}: {g.name}"
    return groups


def apply(opti, groups, elastic):
    """Add the groups to ``opti``; elastic: with slacks, returning their weighted sum."""
    penalty = 0
    for g in groups:
        lb, ub = g.lb, g.ub
        if elastic:
            g.slack = opti.variable()
            opti.subject_to(g.slack >= 0)
            opti.set_initial(g.slack, 1e-3)
            penalty = penalty + g.slack / g.scale
            lb, ub = lb - g.slack, ub + g.slack
        expr = casadi.vec(g.expr)
        if math.isfinite(g.lb) and math.isfinite(g.ub):
            opti.subject_to(opti.bounded(lb * g.factor, expr, ub * g.factor))
        elif math.isfinite(g.lb):
            opti.subject_to(expr >= lb * g.factor)
        else:
            opti.subject_to(expr <= ub * g.factor)
    return penalty


def active(sol, groups, tol=1e-6):
    """Names of the groups at one of their bounds in a solution (the binding limits)."""
    names = []
    for g in groups:
        value = np.atleast_1d(np.asarray(sol.value(g.expr), dtype=float)).ravel()
        f = float(sol.value(g.factor)) if not isinstance(g.factor, float) else g.factor
        span = tol * max(1.0, g.scale)
        low = math.isfinite(g.lb) and np.any(value <= g.lb * f + span)
        high = math.isfinite(g.ub) and np.any(value >= g.ub * f - span)
        if low or high:
            names.append(f"{g.name} ({'lower' if low else 'upper'} limit)")
    return names


def binding(sol, groups, tol=1e-3):
    """Sentences for the groups whose slack a relaxed solution needed, largest first."""
    found = []
    for g in groups:
        if g.slack is None:
            continue
        s = float(sol.value(g.slack))
        if s > tol * g.scale:
            found.append((s / g.scale, g.describe(s)))
    return [text for _, text in sorted(found, reverse=True)]
