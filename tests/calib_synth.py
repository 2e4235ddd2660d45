"""Synthetic measurements of a perturbed robot from the independent model (reference.py).

Shared by the calibration and tolerance tests. The perturbed robot is a Geometry with
per-leg bottom values and changed top scalars (what the file can hold), plus encoder
zero offsets applied to the readings: the true slider displacement is reading + z_i,
the true active angle reading + o_i. Nothing here uses derivation/ or the calibration
code.
"""

import dataclasses
import math

import numpy as np
from scipy.optimize import least_squares

from kinegen import reference as ref


def perturb(g, rng, mm=0.2, deg=0.2):
    """(perturbed geometry, slider zeros (3), theta zeros (3, rad))."""
    b, t = g.bottom, g.top

    def dl():
        return float(rng.uniform(-mm, mm))

    gam = [math.atan2(u[1], u[0]) for u in b.directions]
    gam[0] += math.radians(rng.uniform(-deg, deg))  # rails 2 and 3: drawn last (below)
    bottom = dataclasses.replace(
        b,
        slider_reference=tuple((x + dl(), y + dl()) for x, y in b.slider_reference),
        platform_joints=tuple((x + dl(), y + dl()) for x, y in b.platform_joints),
        rod_lengths=tuple(r + dl() for r in b.rod_lengths),
    )

    def legs(v):  # each leg its own error, as a built robot has
        return tuple(x + dl() for x in v)

    top = dataclasses.replace(
        t,
        base_radius=legs(t.base_radius),
        platform_radius=legs(t.platform_radius),
        lower_link=legs(t.lower_link),
        upper_link=legs(t.upper_link),
    )
    gp = dataclasses.replace(g, bottom=bottom, top=top, needle_length=g.needle_length + dl())
    zeros = np.array([dl() for _ in range(3)])
    thz = np.radians(rng.uniform(-deg, deg, 3))
    # Each rail its own direction, from a child stream (spawning leaves rng's own stream
    # as it was): the designed cases of tests/test_calibration.py (a seed and a row) keep
    # their other values and poses.
    rails = rng.spawn(1)[0]
    gam[1:] = [x + math.radians(rails.uniform(-deg, deg)) for x in gam[1:]]
    dirs = tuple((math.cos(x), math.sin(x)) for x in gam)
    gp = dataclasses.replace(gp, bottom=dataclasses.replace(gp.bottom, rail_directions=dirs))
    # each leg's base and platform angle too, drawn after the rails from the same child
    ang = rails.uniform(-deg, deg, (2, 3))
    top = dataclasses.replace(
        gp.top,
        base_angle_deg=tuple(np.add(gp.top.base_angle_deg, ang[0]).tolist()),
        platform_angle_deg=tuple(np.add(gp.top.platform_angle_deg, ang[1]).tolist()),
    )
    return dataclasses.replace(gp, top=top), zeros, thz


def tool(g, q_true, pose_start, x_top_start):
    """Needle tip and axis in {s} of geometry g at true actuators, by scipy from starts.

    None where the loops do not close from the nominal start (a pose near a fold of the
    top FK, where the perturbed robot has no nearby assembly).
    """
    d, th1 = q_true[:3], q_true[3:]
    sol = least_squares(
        lambda x: ref.bottom_residuals(g, d, x), pose_start, xtol=1e-15, ftol=1e-15, gtol=1e-15
    )
    if np.abs(sol.fun).max() > 1e-9:
        return None
    top = least_squares(ref.top_equations(g, th1), x_top_start, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    if np.abs(top.fun).max() > 1e-9:
        return None
    xt = top.x
    r_sb = np.eye(3)
    r_sb[:2, :2] = ref.rot2(sol.x[2])
    r_bc = ref.rxyz(*xt[3:6])
    tip = np.r_[sol.x[:2], 0.0] + r_sb @ (xt[:3] + r_bc @ np.array([0, 0, g.needle_length]))
    return tip, (r_sb @ r_bc)[:, 2]


def nominal_starts(robot, q):
    """Bottom poses and top unknowns (q, psi, theta_i2) of the nominal robot at q."""
    g = robot.geometry
    pose = robot.fk(q)
    par = robot.parasitic(pose)
    out = []
    for k in range(len(q)):
        x6 = np.r_[par[k, 0], par[k, 1], pose[k, 3], pose[k, 4], pose[k, 5], par[k, 2]]
        pts = ref.platform_points(g, x6)
        th2 = []
        alpha, _, zero = ref.leg_angles(g)
        for i, a in enumerate(alpha):
            e = np.array([np.cos(a), np.sin(a), 0.0])
            t1 = q[k, 3 + i] + zero[i]
            knee = g.top.base_radius[i] * e + g.top.lower_link[i] * (
                np.cos(t1) * e - np.sin(t1) * np.array([0, 0, 1.0])
            )
            v = pts[i] - knee
            th2.append(math.atan2(-v[2], v @ e))
        out.append((pose[k, :3], np.r_[x6, th2]))
    return out


def measure(robot, g_true, zeros, thz, q_read, rng=None, noise=0.0):
    """(tips, axes, ok): measured tips and axes (N, 3) of the true robot at readings q_read.

    Rows the true robot cannot assemble near the nominal one are left out (ok False).
    """
    q_true = np.array(q_read, float)
    q_true[:, :3] += zeros
    q_true[:, 3:] += thz
    tips, axes, ok = [], [], []
    for k, (p0, x0) in enumerate(nominal_starts(robot, q_read)):
        out = tool(g_true, q_true[k], p0, x0)
        ok.append(out is not None)
        if out is not None:
            tips.append(out[0])
            axes.append(out[1])
    tips, axes = np.array(tips), np.array(axes)
    if noise:
        tips = tips + rng.normal(0.0, noise, tips.shape)
    return tips, axes, np.array(ok)
