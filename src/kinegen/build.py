"""``kinegen build``: the main job.

Generate every backend for a geometry, check the NumPy backend against the
independent model (kinegen.reference) and scipy, let every other backend compare
itself with NumPy (its ``check``), run the paper's simulation, and print a report.
Exit status 0 only if every check is within its bound.
"""

import importlib
import json
import time

import numpy as np

from . import progress, render
from . import reference as ref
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


class _Report:
    """Sections of the build report: printed as they end (text), or kept for --json."""

    def __init__(self, as_json):
        self.as_json = as_json
        self.sections = {}

    def section(self, title, rows, key=None):
        self.sections[key or title] = {k: _plain(v) for k, v in rows.items()}
        if self.as_json:
            return
        progress.done()
        print(f"\n{title}")
        for k, value in rows.items():
            text = f"{value:.3g}" if isinstance(value, float) else str(value)
            print(f"  {k:<42} {text}", flush=True)

    def line(self, text):
        if not self.as_json:
            print(text, flush=True)


def _plain(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, dict | list | tuple | str | int | float | bool) or v is None:
        return v
    return str(v)


def build(geometry, out_root=None, n=10000, seed=0, as_json=False):
    """``kinegen build``: generate, check every backend, print the report.

    Returns 0 if every check is within its bound, else 1. With ``as_json`` the report
    is one JSON object on stdout (geometry, sections, "passed") instead of text.
    """
    from . import paths

    t_start = time.perf_counter()
    rng = np.random.default_rng(seed)
    out = _Report(as_json)
    asked, out_root = out_root, paths.default_out_root() if out_root is None else out_root
    report = render.generate(geometry, out_root)
    folder = report["folder"]
    gen = {"folder": folder, "files": len(report["files"])}
    if report["skipped"]:
        gen["status"] = "up to date (inputs hash unchanged)"
    else:
        gen["derive + render [s]"] = report["total_seconds"]
        gen.update(report["info"])
    out.section(f"kinegen build: {geometry.name} ({geometry.source})", gen, "generate")
    for f in report["files"]:
        out.line(f"    {f}")
    progress.say("loading the NumPy module")
    robot = Robot(geometry, load_numpy_module(geometry, out_root))
    progress.done()
    out.line(f"  bottom polynomial degree in t = tan(phi/2): {robot.kin.POLY_DEGREE}")
    ok = True
    progress.say(f"IK -> FK round trip over {n} poses")
    trip = _round_trip(robot, n, rng)
    ok &= trip["max error p_x, p_y, q_z [mm]"] <= ROUND_TRIP_BOUND
    ok &= trip["max error phi, psi_x, psi_y [rad]"] <= ROUND_TRIP_BOUND
    out.section("IK -> FK round trip (NumPy)", trip, "round_trip")
    progress.say("bottom modes and top FK against scipy")
    sci = _scipy_checks(robot, rng)
    ok &= max(sci.values()) <= SCIPY_BOUND
    out.section("Independent numeric solves", sci, "scipy")
    for name, backend in BACKENDS.items():
        if hasattr(backend, "check"):
            progress.say(f"the {name} backend against NumPy")
            rows = backend.check(folder, robot.kin, rng, n)
            ok &= not rows.get("failed", False)
            out.section(f"{name} backend vs NumPy", rows, f"{name}_vs_numpy")
    ok &= _simulation(robot, asked, out)
    seconds = time.perf_counter() - t_start
    if as_json:
        doc = {
            "geometry": {
                "name": geometry.name,
                "source": geometry.source,
                "sha256": geometry.sha256,
            },
            "passed": bool(ok),
            "seconds": round(seconds, 2),
            "sections": out.sections,
        }
        print(json.dumps(doc, indent=2, default=str))
    else:
        print(f"\n{'PASS' if ok else 'FAIL'} in {seconds:.1f} s")
    return 0 if ok else 1


def _simulation(robot, out_root, out):
    try:
        simulate = importlib.import_module("kinegen.simulate")
    except ModuleNotFoundError:
        return True
    name = robot.geometry.name
    folder = f"out/simulate/{name}" if out_root is None else f"{out_root}/simulate/{name}"
    progress.say("the paper's simulation experiments")
    result = simulate.report(robot, folder)
    progress.done()
    out.sections["simulation"] = {"folder": folder, "failed": bool(result.get("failed", False))}
    out.line(f"\nSimulation (the paper's Figs. 6-7), pictures in {folder}")
    out.line(result.get("text", ""))
    return not result.get("failed", False)
