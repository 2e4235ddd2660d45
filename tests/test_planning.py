"""The planner: plans replayed through the NumPy FK (independent of CasADi), limits
checked with the NumPy module's own status, and errors that name the binding limit."""

import json

import numpy as np
import pytest

from kinegen.cli import main
from kinegen.planning import PlanningError, PlanOptions, Task, default_task, plan, replay

FAST = {"objective": "jerk", "knots": 8, "durations": (1.5, 9.0)}


@pytest.fixture(scope="module")
def demo(robot):
    task = default_task(robot)
    return task, plan(task, options=PlanOptions(**FAST), robot=robot)


def test_plan_replays_on_the_line(demo, robot):
    task, p = demo
    report = replay(p, robot, use_c=False)
    assert report["numpy_max_line_deviation_knots_mm"] <= 1e-6
    assert report["numpy_entry_error_mm"] <= 1e-6
    assert report["numpy_target_error_mm"] <= 1e-6
    assert report["numpy_max_line_deviation_1kHz_mm"] <= 0.05  # 1e-7 measured (C2, 8 knots)


def test_plan_respects_limits_by_numpy_status(demo, robot):
    _, p = demo
    opts = p.options
    for phase in p.phases:
        r = robot.kin.ik(phase.pose)  # NumPy: strokes, angles, cones, tilt, reach
        assert np.all(r.status == 0), phase.name
        # q = IK(pose) is a constraint IPOPT holds to 1e-7 in its scaled units (1e-6 mm,
        # 1e-8 rad)
        assert np.allclose(r.value, phase.q, rtol=0, atol=[2e-6] * 3 + [2e-8] * 3)
        assert np.all(np.abs(phase.qd) <= opts.velocity_limits() * (1 + 1e-6))
        assert np.all(np.abs(phase.qdd) <= opts.acceleration_limits() * (1 + 1e-6))
        # at rest at both ends (velocity and acceleration: the trajectory is C2)
        assert np.all(np.abs(phase.qd[[0, -1]]) <= 1e-9 * opts.velocity_limits())
        assert np.all(np.abs(phase.qdd[[0, -1]]) <= 1e-9 * opts.acceleration_limits())
    assert np.allclose(p.approach.q[0], robot.kin.HOME_ACTUATORS)
    assert np.array_equal(p.approach.pose[-1], p.insertion.pose[0])


@pytest.fixture(scope="module")
def min_time(robot):
    task = default_task(robot)
    return task, plan(task, options=PlanOptions(objective="time", knots=50), robot=robot)


def test_fixed_duration_rate_bounds_hold_and_bind(robot):
    """From 30 knots IPOPT has the knot rates of fixed durations, the strokes and the
    active angles as variable bounds, not rows (``ocp._simple``). Minimum jerk over
    durations 5 % above the demo's minimum times: an acceleration runs at its limit,
    none exceeds it at the knots, no velocity on the 1 kHz replay (between knots only
    the Bernstein row bounds it), and the NumPy IK status is OK at every knot."""
    from kinegen.planning import ocp

    opts = PlanOptions(objective="jerk", knots=30, durations=(0.78, 7.2), refine=0)
    assert ocp._simple(opts, opts.knots, True)
    p = plan(default_task(robot), options=opts, robot=robot)
    report = replay(p, robot, use_c=False)
    assert report["numpy_max_line_deviation_knots_mm"] <= 1e-6
    assert report["limit_violations_1kHz"] == 0
    usage = 0.0
    for phase in p.phases:
        assert np.all(robot.kin.ik(phase.pose).status == 0), phase.name
        v = np.max(np.abs(phase.qd) / opts.velocity_limits())
        a = np.max(np.abs(phase.qdd) / opts.acceleration_limits())
        assert max(v, a, report[f"{phase.name}_max_velocity_ratio_1kHz"]) <= 1 + 1e-6
        usage = max(usage, v, a)
    assert usage >= 0.999


def test_insertion_speed_bounds_the_minimum_time(min_time, robot):
    """Minimum time can't beat depth / insertion speed (30 mm at 5 mm/s: 6 s)."""
    task, p = min_time
    assert p.insertion.duration >= task.depth / 5.0 * (1 - 1e-6)
    adv = np.diff(task.progress(robot.needle_tip(p.insertion.pose)))
    assert np.all(adv >= -1e-9)  # the needle never retracts


def test_minimum_time_converges_and_some_rate_limit_binds(min_time, robot):
    """The demo at 50 knots. Minimum time is only minimal if the approach runs at some
    limit: a velocity or acceleration, checked on the plan's own rates against the
    options; the insertion is bounded by its speed limit (30 mm at 5 mm/s: 6 s), and
    the jerk weight (1e-3) and the C2 start and stop cost it less than 20 %."""
    task, p = min_time
    opts = p.options
    report = replay(p, robot, use_c=False)
    assert report["numpy_max_line_deviation_knots_mm"] <= 1e-6
    a = p.approach
    usage = max(
        np.max(np.abs(a.qd) / opts.velocity_limits()),
        np.max(np.abs(a.qdd) / opts.acceleration_limits()),
    )
    assert 0.999 <= usage <= 1 + 1e-6
    bound = task.depth / opts.insertion_speed
    assert bound * (1 - 1e-6) <= p.insertion.duration <= 1.2 * bound
    # Faster than the minimum-jerk blend durations it was warm-started from.
    assert p.approach.duration < 1.0


def test_target_out_of_reach_names_the_limit(robot):
    task = default_task(robot)
    far = Task(task.entry, task.entry + 300.0 * task.axis)
    with pytest.raises(PlanningError, match="target is outside the workspace.*bind") as err:
        plan(far, options=PlanOptions(**FAST), robot=robot)
    assert err.value.binding


def test_too_short_a_duration_names_the_rate_limit(robot):
    task = default_task(robot)
    opts = PlanOptions(objective="jerk", knots=8, durations=(0.15, 9.0))
    with pytest.raises(PlanningError, match="approach: (velocity|acceleration) of .* binds"):
        plan(task, options=opts, robot=robot)


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="entry has a NaN"):
        Task([0, np.nan, 0], [0, 0, 1])
    with pytest.raises(ValueError, match="knots"):
        PlanOptions(knots=2)
    with pytest.raises(ValueError, match="knots must be between 4 and 1000"):
        PlanOptions(knots=3000)
    with pytest.raises(ValueError, match="minimum time needs at least 30 knots"):
        PlanOptions(objective="time", knots=20)
    with pytest.raises(ValueError, match="minimum time needs at least 30 knots"):
        PlanOptions(objective="jerk", knots=20)  # its durations from minimum time
    assert PlanOptions(objective="jerk", knots=20, durations=(2.0, 9.0)).knots == 20
    with pytest.raises(ValueError, match="max_duration"):
        PlanOptions(objective="jerk", durations=(1e9, 1e9))
    with pytest.raises(ValueError, match="solver"):
        PlanOptions(solver="snopt")
    with pytest.raises(ValueError, match="slider_velocity"):
        PlanOptions(slider_velocity=-1)


def test_cli_plan_writes_outputs(tmp_path, capsys):
    out = tmp_path / "plan"
    rc = main(
        [
            "plan",
            "--objective",
            "jerk",
            "--knots",
            "8",
            "--durations",
            "1.5 9",
            "--refine",  # the between-knot check runs in the replay the CLI reports
            "0",
            "--out",
            str(out),
            "--no-c",
        ]
    )
    assert rc == 0
    for name in ("plan.csv", "plan.npz", "actuators.png", "needle_tip.png", "report.json"):
        assert (out / name).stat().st_size > 0
    data = np.load(out / "plan.npz")
    assert data["insertion_q_1kHz"].shape[1] == 6
    assert "numpy_max_line_deviation_knots_mm" in capsys.readouterr().out
    report = json.loads((out / "report.json").read_text())
    from kinegen import render
    from kinegen.robot import Robot

    geometry = Robot.default().geometry
    assert report["geometry"] == geometry.name
    assert report["inputs_hash"] == render.inputs_hash(geometry)
    assert report["solver"] == PlanOptions().solver and report["knots"] == 8
    assert report["return_status"] == "Solve_Succeeded" and report["iterations"] > 0
    header = (out / "plan.csv").read_text().splitlines()[0]
    assert "t [s]" in header and "d_1 [mm]" in header and "theta_11_dot [rad/s]" in header
    rows = (out / "plan_1kHz.csv").read_text().splitlines()
    # 1 kHz: one row per millisecond of both phases (1.5 s + 9 s) plus the end knots
    assert len(rows) - 1 == pytest.approx(10500 + 2, abs=2)


def test_fatrop_and_ipopt_agree(robot):
    """The same staged problem solved by FATROP and by IPOPT (two independent
    interior-point codes, Riccati against MUMPS): the same optimum. At 30 knots, with
    no fallback: at the tests' 8 knots FATROP does not converge (before the compiled
    derivatives too), and this test passed comparing IPOPT's fallback with IPOPT."""
    task = default_task(robot)
    opts = {**FAST, "knots": 30, "refine": 0, "fallback": False}
    plans = [
        plan(task, options=PlanOptions(**opts, solver=s), robot=robot) for s in ("fatrop", "ipopt")
    ]
    assert [p.stats["solvers_all"] for p in plans] == [["fatrop"], ["ipopt"]]
    costs = [_jerk_cost(p) for p in plans]
    # Both stop at a KKT tolerance of 1e-6 on a flat optimum, which leaves the costs
    # about 1e-4 apart (1.7e-4 measured after a 1e-13 change of the start pose).
    assert costs[0] == pytest.approx(costs[1], rel=1e-3)
    # The cost is flat in the roll about the needle axis and nearly so in how the
    # slow insertion spreads its advance (tips 0.16 mm apart at equal cost), so the
    # trajectories are compared through the independent replay, not to each other.
    for p in plans:
        assert replay(p, robot, use_c=False)["numpy_max_line_deviation_knots_mm"] <= 1e-6


def test_cold_minimum_jerk_barrier_start_reaches_the_same_optimum(robot):
    """At 40-200 knots IPOPT's cold minimum-jerk solve starts its barrier at
    ``ocp.COLD_MU_INIT`` (fewer iterations): the same optimum as from IPOPT's default
    start (mu 0.1), and every rate within its limit at the knots."""
    from kinegen.planning import ocp

    task = default_task(robot)
    opts = {"objective": "jerk", "knots": 50, "durations": (1.5, 9.0), "refine": 0}
    assert ocp.COLD_MU_KNOTS[0] <= opts["knots"] <= ocp.COLD_MU_KNOTS[1]
    cold, default = (
        plan(task, options=PlanOptions(**opts, solver_options=extra), robot=robot)
        for extra in ({}, {"mu_init": 0.1})
    )
    assert cold.stats["iterations"] < default.stats["iterations"]  # 12 against 19
    assert _jerk_cost(cold) == pytest.approx(_jerk_cost(default), rel=1e-4)
    for phase in cold.phases:
        assert np.all(np.abs(phase.qd) <= cold.options.velocity_limits() * (1 + 1e-6))
        assert np.all(np.abs(phase.qdd) <= cold.options.acceleration_limits() * (1 + 1e-6))


def _jerk_cost(p):
    """Integral of the squared jerk over the acceleration limits, from the plan's own
    knots (each interval's constant jerk times its length)."""
    amax = p.options.acceleration_limits()
    return sum(float(np.sum((ph.jerk / amax) ** 2) * np.diff(ph.t)[0]) for ph in p.phases)


def test_replanning_warm_start_matches_a_cold_plan(min_time, robot):
    """Re-planning after the target moved 2 mm, warm-started from the previous plan,
    reaches the same optimum as a cold plan of the moved task (and skips the static
    solve and the minimum-jerk step)."""
    task, first = min_time
    opts = first.options
    moved = Task(task.entry, task.target + np.array([2.0, 0.0, 0.0]))
    warm = plan(moved, options=opts, robot=robot, previous=first)
    cold = plan(moved, options=opts, robot=robot)
    assert warm.stats["warm_started"] and not cold.stats["warm_started"]
    assert warm.stats["trajectory_solves"] == 1
    total = [p.approach.duration + p.insertion.duration for p in (warm, cold)]
    assert total[0] == pytest.approx(total[1], rel=1e-5)
    tips = robot.needle_tip(warm.insertion.pose)
    assert np.linalg.norm(tips[-1] - moved.target) <= 1e-6


def test_edge_target_plans_or_names_the_limit(robot):
    """Targets deeper along the demo axis, up to beyond the workspace edge: each plans
    (its replay through the NumPy FK on the line) or fails with a PlanningError that
    names a limit, never a solver assertion."""
    task = default_task(robot)
    for depth in (90.0, 120.0):
        far = Task(task.entry, task.entry + depth * task.axis)
        try:
            p = plan(far, options=PlanOptions(**FAST), robot=robot)
        except PlanningError as err:
            assert "binds" in str(err) or "outside the workspace" in str(err), str(err)
            continue
        report = replay(p, robot, use_c=False)
        assert report["numpy_max_line_deviation_knots_mm"] <= 1e-6


def test_replay_uses_the_plans_own_geometry(asym_robot, robot):
    """The C FK the replay runs for the asymmetric robot is that robot's (rendered for
    it): it agrees with the asymmetric NumPy FK, while the default robot's C does not."""
    from kinegen.planning.replay import c_fk

    fk, reason = c_fk(asym_robot.geometry)
    if fk is None:
        pytest.skip(reason)
    q = asym_robot.kin.HOME_ACTUATORS + np.linspace(-1, 1, 6)[:, None] * [1, -1, 1, 0.01, 0, -0.01]
    ref = asym_robot.kin.fk(q)
    assert np.all(ref.status == 0)
    poses, status = fk(q)
    assert np.all(status == 0)
    assert np.allclose(poses, ref.value, rtol=0, atol=1e-9)
    other, status = c_fk(robot.geometry)[0](q)
    assert np.any(status != 0) or not np.allclose(other, ref.value, rtol=0, atol=1e-3)


@pytest.mark.parametrize("simple", [False, True])
def test_compiled_derivatives_match_casadi_ad(robot, simple, monkeypatch):
    """The hand-assembled Jacobian, gradient and Lagrangian Hessian (compiled knot
    kernels, chain rule through the knot outputs, one permutation into the global
    sparsity) against CasADi's own AD of the same NLP over the SX knot Function, at a
    random point near home, for both objectives, with the limits as rows and (IPOPT
    from 30 knots, here forced at 4) as simple bounds."""
    import casadi

    from kinegen.planning import compiled, ocp
    from kinegen.planning.model import casadi_functions

    monkeypatch.setattr(ocp, "SIMPLE_MIN_KNOTS", 0 if simple else 10**6)
    module, functions = casadi_functions(robot.geometry)
    rng = np.random.default_rng(7)
    n = 4
    for fixed in (True, False):
        staged = ocp.Staged(module, functions, PlanOptions(), n, fixed)
        nlp = staged._ad_nlp()
        w, p = nlp["x"], nlp["p"]
        lam_f, lam_g = casadi.MX.sym("lam_f"), casadi.MX.sym("lam_g", staged.lbg.size)
        lagrangian = lam_f * nlp["f"] + casadi.dot(lam_g, nlp["g"])
        ref = casadi.Function(
            "ref",
            [w, p, lam_f, lam_g],
            [
                casadi.gradient(nlp["f"], w),
                casadi.jacobian(nlp["g"], w),
                casadi.hessian(lagrangian, w)[0],
            ],
        )
        home = np.asarray(module.HOME_POSE, dtype=float) / ocp.POSE_SCALE
        w0 = 1.0 + 0.1 * rng.normal(size=staged.nw)
        for k in range(2 * n + 1):
            c = staged.col[k] + ocp.NX
            w0[c : c + 6] = home + 0.01 * rng.normal(size=6)
        p0 = rng.normal(size=ocp.NP)
        p0[-14:] = np.abs(p0[-14:]) + 0.5  # limits and weights positive
        l0 = rng.normal(size=staged.lbg.size)
        grad, jac, hess = (np.asarray(casadi.densify(v)) for v in ref(w0, p0, 0.7, l0))
        d = staged.derivatives
        assert np.allclose(np.asarray(d["fatrop"]["grad_f"](w0, p0)).ravel(), grad.ravel())
        _, J = d["fatrop"]["jac_g"](w0, p0)
        assert np.allclose(np.asarray(casadi.densify(J)), jac, rtol=1e-12, atol=1e-12)
        grad_l, H = d["fatrop"]["hess_lag"](w0, p0, 0.7, l0)
        scale = np.abs(hess).max()
        assert np.allclose(np.asarray(casadi.densify(H)), hess, rtol=0, atol=1e-12 * scale)
        assert np.allclose(np.asarray(grad_l).ravel(), 0.7 * grad.ravel() + jac.T @ l0)
        H_up = np.asarray(casadi.densify(d["ipopt"]["hess_lag"](w0, p0, 0.7, l0)))
        assert np.allclose(H_up, np.triu(hess), rtol=0, atol=1e-12 * scale)
    kernels, reason = compiled.kernels(module)
    if not reason:  # the C library against the SX kernels it was printed from
        sx = compiled.sx_kernels(module)
        pose, mu = np.asarray(module.HOME_POSE, dtype=float) + 0.01, rng.normal(size=35)
        for name, args in (("knot", [pose]), ("knot_jac", [pose]), ("knot_hess", [pose, mu])):
            a, b = (np.asarray(casadi.densify(f[name](*args))) for f in (sx, kernels))
            assert np.allclose(a, b, rtol=1e-13, atol=1e-13 * np.abs(a).max())


def test_vertical_insertion_replays_without_ambiguous_samples(robot):
    """An insertion along z_s keeps the top platform symmetric (theta_11 = theta_21 =
    theta_31 at 7,436 of the 10,502 samples of this plan), where the top FK polynomial
    has a double root: an earlier NumPy FK listed that mode twice and reported 82 of
    these samples AMBIGUOUS (the bench task (-12, 8, 0) mm along z_s was refused for
    it). The replay (NumPy FK, every sample's status) finds none, and no limit crossed."""
    from kinegen.planning.replay import between_knots, interpolate

    entry = robot.needle_tip(robot.home) + np.array([-12.0, 8.0, 0.0])
    task = Task(entry, entry + [0.0, 0.0, 25.0])
    p = plan(task, options=PlanOptions(**FAST, refine=0), robot=robot)  # checked below
    q = np.vstack([interpolate(ph)[1] for ph in p.phases])
    assert np.sum(np.ptp(q[:, 3:], axis=1) <= 1e-12) > 1000  # the symmetric top
    check = between_knots(p, robot)
    assert check["limit_violations_1kHz"] == 0, check["first_violation"]


def test_saved_solver_is_loaded_and_a_broken_file_rebuilt(tmp_path, monkeypatch):
    """``planning.saved``: the second request loads the saved solver (build not called)
    and it solves as the built one; a truncated file is rebuilt, not trusted; other
    parts name another file; only the KEEP most recently used files stay."""
    import os

    import casadi

    from kinegen.planning import saved

    builds = []

    def build():
        builds.append(1)
        x, p = casadi.MX.sym("x", 2), casadi.MX.sym("p")
        nlp = {"x": x, "p": p, "f": casadi.sumsqr(x - p), "g": x[0] + x[1]}
        return casadi.nlpsol(
            "toy", "ipopt", nlp, {"print_time": False, "ipopt.sb": "yes", "ipopt.print_level": 0}
        )

    args = {"x0": [0, 0], "p": 3.0, "lbg": 1.0, "ubg": 1.0}
    first = saved.solver(("toy", 1), build, tmp_path)
    again = saved.solver(("toy", 1), build, tmp_path)
    assert len(builds) == 1
    # the constrained minimum of |x - (3, 3)|^2 on x0 + x1 = 1, by hand: (0.5, 0.5)
    for s in (first, again):
        assert np.allclose(np.asarray(s(**args)["x"]).ravel(), [0.5, 0.5], atol=1e-7)
    (path,) = tmp_path.glob("fatrop-*.casadi")
    path.write_bytes(path.read_bytes()[:100])
    rebuilt = saved.solver(("toy", 1), build, tmp_path)
    assert len(builds) == 2
    assert np.allclose(np.asarray(rebuilt(**args)["x"]).ravel(), [0.5, 0.5], atol=1e-7)
    saved.solver(("toy", 2), build, tmp_path)
    assert len(builds) == 3 and len(list(tmp_path.glob("fatrop-*.casadi"))) == 2
    monkeypatch.setattr(saved, "KEEP", 2)
    two = tmp_path / f"fatrop-{saved._digest(('toy', 2))}.casadi"
    os.utime(two, (two.stat().st_atime, two.stat().st_mtime - 100))  # the oldest
    saved.solver(("toy", 1), build, tmp_path)  # loaded: now the most recently used
    saved.solver(("toy", 3), build, tmp_path)  # the third: ("toy", 2) goes
    assert len(builds) == 4 and len(list(tmp_path.glob("fatrop-*.casadi"))) == 2
    assert not two.exists()
    saved.solver(("toy", 1), build, tmp_path)
    assert len(builds) == 4


def test_heap_thresholds_after_nested_solves(monkeypatch):
    """``planning.heap``: raised while a solve runs, left at the after-values (or the
    caller's own, ``set_after``) when the outermost solve ends, not by an inner one."""
    from kinegen.planning import heap

    calls = []
    monkeypatch.setattr(heap, "_MALLOPT", lambda what, value: calls.append((what, value)))
    monkeypatch.setattr(heap, "_AFTER", dict(heap._AFTER))
    mm, tr = heap.M_MMAP_THRESHOLD, heap.M_TRIM_THRESHOLD
    with heap.kept():
        with heap.kept():
            pass
        assert calls == [(mm, heap.DURING), (tr, heap.DURING)]
    assert calls[2:] == [(mm, heap.AFTER_MMAP), (tr, heap.AFTER_TRIM)]
    heap.set_after(2**20, 2**21)
    with heap.kept():
        pass
    assert calls[-2:] == [(mm, 2**20), (tr, 2**21)]
