"""``kinegen build``: the main job.

Generate every backend for a geometry, check the NumPy backend against the
independent model (kinegen.reference) and scipy, let every other backend compare
itself with NumPy (its ``check``), run the paper's simulation, and print a report.
Exit status 0 only if every check is within its bound.
"""

import importlib
import time

import numpy as np

from . import reference as ref
from . import render
from .backends import BACKENDS
from .robot import Robot, load_numpy_module

ROUND_TRIP_BOUND = 1e-9  # mm and rad, the bound
SCIPY_BOUND = 1e-6


def _round_trip(robot, n, rng):
    pose = ref.sample_poses(robot, n, rng)
    t0 = time.perf_counter()
    q = robot.ik(pose)
    t_ik = time.perf_counter() - t0
    t0 = time.perf_counter()
    back = robot.fk(q)
    t_fk = time.perf_counter() - t0
    err = np.abs(back - pose)
    return {
        "poses": n,
        "max error p_x, p_y, q_z [mm]": float(err[:, [0, 1, 3]].max()),
        "max error phi, psi_x, psi_y [rad]": float(err[:, [2, 4, 5]].max()),
        "NumPy IK [poses/s]": n / t_ik,
        "NumPy FK [poses/s]": n / t_fk,
    }


def _scipy_checks(robot, rng, count=5):
    """Bottom modes and top FK of a few poses against scipy from scratch."""
    g = robot.geometry
    worst_bottom = worst_top = 0.0
    for pose in ref.sample_poses(robot, count, rng):
        q = robot.ik(pose)
        modes, valid, _ = robot.bottom.fk_all(q[:3])
        for x in ref.scipy_bottom_modes(g, q[:3], rng, starts=40):
            worst_bottom = max(worst_bottom, float(np.abs(modes[valid] - x).max(1).min()))
        x0 = np.r_[0.0, 0.0, robot.home[3], 0.0, 0.0, 0.0, robot.kin.HOME_THETA2]
        sol = ref.scipy_top_fk(g, q[3:], x0)
        if np.abs(sol.fun).max() < 1e-8:
            worst_top = max(worst_top, float(np.abs(sol.x[2:5] - robot.fk(q)[3:]).max()))
    return {"bottom modes vs scipy [max dist]": worst_bottom, "top FK vs scipy.root": worst_top}


def _print_section(title, rows):
    print(f"\n{title}")
    for key, value in rows.items():
        text = f"{value:.3g}" if isinstance(value, float) else str(value)
        print(f"  {key:<42} {text}")


def build(geometry, out_root=None, n=10000, seed=0):
    t_start = time.perf_counter()
    rng = np.random.default_rng(seed)
    report = render.generate(geometry, out_root)
    folder = report["folder"]
    gen = {"folder": folder, "files": len(report["files"])}
    if report["skipped"]:
        gen["status"] = "up to date (inputs hash unchanged)"
    else:
        gen["derive + render [s]"] = report["total_seconds"]
        gen.update(report["description"].info)
    _print_section(f"kinegen build: {geometry.name} ({geometry.source})", gen)
    for f in report["files"]:
        print(f"    {f}")
    robot = Robot(geometry, load_numpy_module(geometry, out_root))
    print(f"  bottom polynomial degree in t = tan(phi/2): {robot.kin.POLY_DEGREE}")
    ok = True
    trip = _round_trip(robot, n, rng)
    ok &= trip["max error p_x, p_y, q_z [mm]"] <= ROUND_TRIP_BOUND
    ok &= trip["max error phi, psi_x, psi_y [rad]"] <= ROUND_TRIP_BOUND
    _print_section("IK -> FK round trip (NumPy)", trip)
    sci = _scipy_checks(robot, rng)
    ok &= max(sci.values()) <= SCIPY_BOUND
    _print_section("Independent numeric solves", sci)
    for name, backend in BACKENDS.items():
        if hasattr(backend, "check"):
            rows = backend.check(folder, robot.kin, rng, n)
            ok &= not rows.get("failed", False)
            _print_section(f"{name} backend vs NumPy", rows)
    ok &= _simulation(robot, out_root)
    print(f"\n{'PASS' if ok else 'FAIL'} in {time.perf_counter() - t_start:.1f} s")
    return 0 if ok else 1


def _simulation(robot, out_root):
    try:
        simulate = importlib.import_module("kinegen.simulate")
    except ModuleNotFoundError:
        return True
    out = "out/simulate" if out_root is None else f"{out_root}/simulate"
    result = simulate.report(robot, out)
    print(f"\nSimulation (the paper's Figs. 6-7), pictures in {out}")
    print(result.get("text", ""))
    return not result.get("failed", False)
