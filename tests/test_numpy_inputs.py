"""The NumPy API refuses malformed input at the entry of every public function with an
error naming the function, the argument and the expected shape (kinegen.arrays)."""

import numpy as np
import pytest

from kinegen.arrays import ArrayInputError, rows

# function -> (argument names, widths) of the generated module's entry points
ENTRIES = {
    "ik": (["pose"], [6]),
    "fk": (["q"], [6]),
    "bottom_ik": (["pose"], [3]),
    "bottom_fk": (["d"], [3]),
    "bottom_fk_all": (["d"], [3]),
    "top_ik": (["pose"], [3]),
    "top_ik_full": (["pose"], [3]),
    "top_fk": (["theta1"], [3]),
    "top_fk6": (["theta1"], [3]),
    "top_fk_all": (["theta1"], [3]),
    "top_fk_modes": (["theta1"], [3]),
    "top_fk_joints": (["theta1"], [3]),
    "transform": (["pose"], [6]),
    "needle_tip": (["pose"], [6]),
    "jacobian": (["q", "pose"], [6, 6]),
}
BAD = {
    "0-d": (lambda n: np.float64(1.0), "got shape ()"),
    "None": (lambda n: None, "got None"),
    "column": (lambda n: np.zeros((n, 1)), "got shape ({n}, 1)"),
    "empty": (lambda n: np.zeros(0), "got shape (0,)"),
    "short": (lambda n: np.zeros(n - 1), "got shape"),
    "complex": (lambda n: np.zeros(n) + 1j, "complex"),
    "object": (lambda n: np.array([None] * n, dtype=object), "object"),
    "masked": (lambda n: np.ma.masked_array(np.zeros(n), mask=[1] + [0] * (n - 1)), "masked"),
    "string": (lambda n: "0 0 0", "string"),
}


def _good(robot, fn, width):
    pose, q = robot.home, robot.ik(robot.home)
    if fn.startswith("bottom"):
        return (pose if fn.endswith("ik") else q)[:3]
    if fn.startswith("top"):
        return (pose if "ik" in fn else q)[3:]
    return pose


@pytest.mark.parametrize("bad", sorted(BAD))
@pytest.mark.parametrize("fn", sorted(ENTRIES))
def test_entry_refuses_malformed_input(robot, fn, bad):
    names, widths = ENTRIES[fn]
    make, words = BAD[bad]
    for k, (name, n) in enumerate(zip(names, widths, strict=True)):
        args = [_good(robot, fn, w) for w in widths]
        if fn == "jacobian":
            args = [robot.ik(robot.home), robot.home]
        args[k] = make(n)
        with pytest.raises(ArrayInputError) as err:
            getattr(robot.kin, fn)(*args)
        msg = str(err.value)
        assert msg.startswith(f"{fn}: {name}") and f"(..., {n})" in msg, msg
        assert words.format(n=n) in msg, msg


@pytest.mark.parametrize("fn", ["fk", "bottom_fk", "top_fk", "top_fk6"])
def test_previous_is_checked_too(robot, fn):
    n = 6 if fn == "fk" else 3
    q = robot.ik(robot.home)
    q = q if fn == "fk" else (q[:3] if fn.startswith("bottom") else q[3:])
    with pytest.raises(
        ArrayInputError, match=rf"{fn}: previous .*\(\.\.\., {n}\).*got shape \(2,\)"
    ):
        getattr(robot.kin, fn)(q, np.zeros(2))
    with pytest.raises(ArrayInputError, match="complex"):
        getattr(robot.kin, fn)(q, np.zeros(n) + 1j)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_functions_without_status_refuse_non_finite(robot, bad):
    pose = np.tile(robot.home, (3, 1))
    pose[2, 4] = bad
    for fn in ["needle_tip", "transform", "parasitic"]:
        with pytest.raises(ArrayInputError, match=rf"{fn}: pose: row \(2,\) is not finite"):
            getattr(robot.kin, fn)(pose)
    q = robot.ik(robot.home)
    with pytest.raises(ArrayInputError, match="jacobian: pose: its value is not finite"):
        robot.kin.jacobian(q, pose[2])
    bad_q = q.copy()
    bad_q[0] = bad
    with pytest.raises(ArrayInputError, match="jacobian: q"):
        robot.jacobian(bad_q, robot.home)


def test_solvers_keep_row_statuses_for_non_finite(robot):
    pose = np.tile(robot.home, (2, 1))
    pose[1, 0] = np.nan
    r = robot.ik(pose, check=False)
    assert list(r.status) == [0, 1]  # per row, as C: BAD_INPUT, not an exception


def test_accepted_inputs(robot):
    home = robot.home
    assert robot.kin.ik(list(home)).status == 0  # a list
    assert robot.kin.ik(np.zeros((0, 6))).value.shape == (0, 6)  # an empty batch
    assert robot.kin.ik(np.tile(home, (2, 3, 1))).value.shape == (2, 3, 6)
    ints = np.array([0, 0, 0, 250, 0, 0])
    np.testing.assert_array_equal(robot.kin.ik(ints).value, robot.kin.ik(home).value)
    np.testing.assert_allclose(robot.parasitic(home[3:]), robot.parasitic(home))


def test_rows_helper():
    assert rows(None, "x", 3, "f", optional=True) is None
    assert rows([[1, 2, 3]], "x", 3, "f").dtype == np.float64
    with pytest.raises(ArrayInputError, match=r"f: x: row \(1, 0\) is not finite"):
        rows(np.array([[[0, 0, 0]], [[0, np.nan, 0]]]), "x", 3, "f", finite=True)
    with pytest.raises(ArrayInputError, match="ragged|sequence"):
        rows([[1, 2, 3], [1]], "x", 3, "f")
    with pytest.raises(ValueError):  # ArrayInputError is a ValueError (the CLI's exit 1)
        rows(None, "x", 3, "f")


def test_nan_rows_opt_in_passes_failed_rows(robot):
    pose = np.tile(robot.home, (3, 1))
    pose[1, 0] = np.nan
    tip = robot.needle_tip(pose, nan_rows=True)
    assert np.isnan(tip[1]).all() and np.isfinite(tip[[0, 2]]).all()
    np.testing.assert_allclose(tip[0], [0.0, 0.0, 250.0 + robot.kin.NEEDLE_LENGTH])
    assert np.isnan(robot.transform(pose, nan_rows=True)[1]).all()
