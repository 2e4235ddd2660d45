"""A measured robot (examples/per_leg.toml: every leg its own radii, links, angles and
encoder zero, sliders with their own zeros, no tilt limit) through the backends and the
analyses that the NumPy tests do not reach: CasADi against NumPy, planning replayed
through the NumPy FK, and the workspace without the tilt limit. The NumPy module itself
is checked against the independent model by the any_robot tests (test_roundtrip,
test_fk_independent, test_top_fk_fast, test_jacobians) and the C by test_c_backend.
"""

import importlib.util

import numpy as np
import pytest

from kinegen import reference as ref
from kinegen import render
from kinegen import workspace as ws
from kinegen.planning import PlanOptions, default_task, plan, replay

TOL = 1e-11


@pytest.fixture(scope="module")
def casadi_module(descriptions, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("per_leg_casadi")
    files = render.render_backend(descriptions("per_leg")[1], "casadi", "per_leg.toml")
    for rel, text in files.items():
        (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp / rel).write_text(text)
    path = next(tmp.rglob("*_casadi.py"))
    spec = importlib.util.spec_from_file_location("per_leg_casadi", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _rel(a, b):
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


def test_casadi_matches_numpy_on_the_whole_workspace(per_leg_robot, casadi_module, rng):
    r, cm = per_leg_robot, casadi_module
    fns = cm.functions()
    pose = ref.sample_poses(r, 1500, rng)
    q = r.ik(pose)
    assert _rel(cm.batch(fns["ik"], pose)[0], q) <= TOL
    tip, _ = cm.batch(fns["needle_tip"], pose)
    assert _rel(tip, r.kin.needle_tip(pose)) <= TOL
    assert _rel(cm.batch(fns["parasitic"], pose)[0], r.kin.parasitic(pose)) <= TOL
    j_pose, j_twist, _ = cm.batch(fns["jacobian"], q, pose)
    jp, jt, _ = r.kin.jacobian(q, pose)
    assert np.max(np.abs(j_twist - jt)) / np.abs(jt).max() <= TOL
    assert _rel(j_pose, jp) <= TOL
    # Newton from a nearby seed (CasADi's FK) lands on the pose the actuators came from.
    seed = pose + rng.normal(0, 1, pose.shape) * np.array([0.3, 0.3, 0.003, 0.3, 0.003, 0.003])
    back, residual = cm.batch(fns["fk"], q, seed)
    assert _rel(back, pose) <= 1e-9
    assert np.max(np.abs(residual)) < 1e-8


def test_a_plan_replays_within_the_per_leg_limits(per_leg_robot):
    r = per_leg_robot
    task = default_task(r)
    p = plan(task, options=PlanOptions(objective="jerk", knots=8, durations=(1.5, 9.0)), robot=r)
    report = replay(p, r, use_c=False)
    assert report["numpy_max_line_deviation_knots_mm"] <= 1e-6
    assert report["numpy_target_error_mm"] <= 1e-6
    for phase in p.phases:
        back = r.kin.ik(phase.pose)  # the per-leg robot's own limits and statuses
        assert np.all(back.status == 0), phase.name
        assert np.allclose(back.value, phase.q, rtol=0, atol=5e-8)


def test_the_workspace_without_a_tilt_limit(per_leg_robot):
    """The file leaves tilt_limit_deg out: no tilt edge, the cone and reach bound it."""
    r = per_leg_robot
    assert r.geometry.top.tilt_limit is None
    psi = np.radians(np.arange(-40.0, 40.0 + 0.5, 1.0))
    _, s = ws.top_summary(r, 250.0, psi)
    assert "tilt" not in s["edge_limits"] and s["edge_limits"]
    assert s["max_tilt_deg"] > 25.0  # beyond the default's 25 deg tilt limit
    span = ws.qz_range(r, n=2001)
    assert span["min"] < r.geometry.home[3] < span["max"]
