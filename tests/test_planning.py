"""The planner: plans replayed through the NumPy FK (independent of CasADi), limits
checked with the NumPy module's own status, and errors that name the binding limit."""

import numpy as np
import pytest

from kinegen.cli import main
from kinegen.planning import PlanningError, PlanOptions, Task, default_task, plan, replay

FAST = {"objective": "jerk", "knots": 12, "durations": (1.5, 9.0)}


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
    assert report["numpy_max_line_deviation_1kHz_mm"] <= 0.05  # measured 3e-4 at 12 knots


def test_plan_respects_limits_by_numpy_status(demo, robot):
    _, p = demo
    opts = p.options
    for phase in p.phases:
        r = robot.kin.ik(phase.pose)  # NumPy: strokes, angles, cones, tilt, reach
        assert np.all(r.status == 0), phase.name
        assert np.allclose(r.value, phase.q, rtol=0, atol=1e-9)
        assert np.all(np.abs(phase.qd) <= opts.velocity_limits() * (1 + 1e-6))
        assert np.all(np.abs(phase.qdd) <= opts.acceleration_limits() * (1 + 1e-6))
        assert np.all(phase.qd[[0, -1]] == 0)  # at rest at both ends
    assert np.allclose(p.approach.q[0], robot.kin.HOME_ACTUATORS)
    assert np.array_equal(p.approach.pose[-1], p.insertion.pose[0])


def test_insertion_speed_bounds_the_minimum_time(robot):
    """Minimum time can't beat depth / insertion speed (30 mm at 5 mm/s: 6 s)."""
    task = default_task(robot)
    p = plan(task, options=PlanOptions(objective="time", knots=8), robot=robot)
    assert p.insertion.duration >= task.depth / 5.0 * (1 - 1e-6)
    adv = np.diff(task.progress(robot.needle_tip(p.insertion.pose)))
    assert np.all(adv >= -1e-9)  # the needle never retracts


def test_minimum_time_converges_and_some_rate_limit_binds(robot):
    """The demo at 50 knots (it hit the iteration cap at 100 before the warm start).
    Minimum time is only minimal if the approach runs at some limit: a velocity or
    acceleration, checked on the plan's own rates against the options, or the
    insertion at its speed limit (30 mm at 5 mm/s: 6 s)."""
    task = default_task(robot)
    opts = PlanOptions(objective="time", knots=50)
    p = plan(task, options=opts, robot=robot)
    report = replay(p, robot, use_c=False)
    assert report["numpy_max_line_deviation_knots_mm"] <= 1e-6
    a = p.approach
    usage = max(
        np.max(np.abs(a.qd) / opts.velocity_limits()),
        np.max(np.abs(a.qdd) / opts.acceleration_limits()),
    )
    assert 0.999 <= usage <= 1 + 1e-6
    assert p.insertion.duration == pytest.approx(task.depth / opts.insertion_speed, rel=1e-3)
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
