"""The generated C under AddressSanitizer + UndefinedBehaviorSanitizer on random and
adversarial rows (NaN, Inf, huge and tiny values, unreachable and singular
configurations, limits hit exactly). ASan cannot be loaded into Python, so a standalone
driver (tests/fuzz/driver_main.c) reads the rows from stdin, runs every public
function with the contract checks of tests/fuzz/exercise.h (finite outputs on success,
untouched outputs on failure, valid codes) and prints the statuses; these must equal
the statuses of the ordinary (ctypes) build on the same rows, and in double those of
the NumPy backend (an independent implementation of the same contract)."""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from kinegen import cbuild, paths
from kinegen.robot import Robot

FOLDER = paths.GENERATED / "paper_table1" / "c"
FUZZ = Path(__file__).parent / "fuzz"
SAN_CC = next((cc for cc in ("clang", "gcc") if shutil.which(cc)), None)
SPECIAL = [np.nan, np.inf, -np.inf, 1e308, -1e308, 1e-310, 0.0, -0.0, 1e10, -1e10, np.pi]
# Order of the statuses the driver prints (exercise.h) and the matching shim calls.
CALLS = [
    ("bottom_ik", ["pose3"]),
    ("bottom_fk", ["q3"]),
    ("bottom_fk_nearest", ["q3", "prev3"]),
    ("bottom_fk_all", ["q3"]),
    ("top_ik", ["pose_t"]),
    ("top_ik_full", ["pose_t"]),
    ("top_fk_joints", ["q_t", None]),
    ("top_fk_joints", ["q_t", "seed"]),
    ("top_fk", ["q_t"]),
    ("top_fk_nearest", ["q_t", "prev_t"]),
    ("top_fk6", ["q_t", "prev_t"]),
    ("parasitic", ["pose_t"]),
    ("ik", ["pose"]),
    ("fk", ["q"]),
    ("fk_nearest", ["q", "prev"]),
    ("transform", ["pose"]),
    ("needle_tip", ["pose"]),
    ("jacobian", ["q", "pose"]),
    ("top_fk_all", ["q_t"]),
]


def _rows(kin, rng, n_random=1500, n_special=1500):
    x = cbuild.random_inputs(kin, rng, n_random)
    seed = kin.HOME_THETA2 + rng.normal(0.0, 0.2, (n_random, 3))
    random = np.hstack([x["pose"], x["q"], x["previous"], seed])
    home = np.r_[kin.HOME_POSE, kin.HOME_ACTUATORS, kin.HOME_POSE, kin.HOME_THETA2]
    special = np.repeat(home[None], n_special, 0)
    k = rng.integers(1, 4, n_special)  # 1-3 entries per row replaced by a special value
    for i in range(n_special):
        cols = rng.choice(21, k[i], replace=False)
        special[i, cols] = rng.choice(SPECIAL, k[i])
    edge = np.repeat(home[None], 6, 0)
    edge[0, 6:9] = [-200.0, 100.0, 100.0]  # d_2 = d_3: the elimination degenerates
    edge[1, 18:21] = 0.0  # upper links horizontal: dD/dtheta_2 singular
    edge[2, 6] = kin.STROKE_MAX[0]  # a slider exactly at its stroke
    edge[3, 9:12] = kin.THETA_MIN  # active angles exactly at their limit
    edge[4, 3] = 1e4  # platform out of reach
    edge[5, 2] = np.pi  # phi = pi
    return random, np.vstack([special, edge])


def _build_driver(tmp, extra=()):
    exe = tmp / "driver"
    cmd = [SAN_CC, *cbuild.WARN, "-O1", "-g", "-fsanitize=address,undefined"]
    cmd += ["-fno-sanitize-recover=all", "-fno-omit-frame-pointer", *extra]
    cmd += ["-DKG_GEOMETRY=paper_table1", "-DKG_GEOMETRY_UC=PAPER_TABLE1"]
    cmd += [f"-I{FOLDER}", f"-I{FUZZ}", str(FUZZ / "driver_main.c")]
    cmd += [str(FOLDER / "paper_table1_kinematics.c"), "-o", str(exe), "-lm"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0 and "cannot find" in res.stderr:
        pytest.skip(f"sanitizer runtime missing: {res.stderr.strip()[:200]}")
    assert res.returncode == 0, res.stderr
    return exe


def _run_driver(exe, rows):
    text = "\n".join(" ".join(repr(float(v)) for v in row) for row in rows) + "\n"
    env = {"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0", "UBSAN_OPTIONS": "print_stacktrace=1"}
    res = subprocess.run([str(exe)], input=text, capture_output=True, text=True, env=env)
    assert res.returncode == 0, res.stderr[-3000:]
    assert "runtime error" not in res.stderr and "Sanitizer" not in res.stderr, res.stderr
    out = np.array([[int(v) for v in line.split()] for line in res.stdout.splitlines()])
    assert out.shape == (len(rows), len(CALLS))
    return out


def _numpy_statuses(kin, rows):
    """The NumPy backend's status for each entry of CALLS that has one (None: no status)."""
    pose, q, prev, seed = rows[:, 0:6], rows[:, 6:12], rows[:, 12:18], rows[:, 18:21]
    return {
        "bottom_ik": kin.bottom_ik(pose[:, :3]).status,
        "bottom_fk": kin.bottom_fk(q[:, :3]).status,
        "bottom_fk_nearest": kin.bottom_fk(q[:, :3], prev[:, :3]).status,
        "bottom_fk_all": kin.bottom_fk_all(q[:, :3])[2],
        "top_ik": kin.top_ik(pose[:, 3:]).status,
        "top_ik_full": kin.top_ik_full(pose[:, 3:]).status,
        ("top_fk_joints", None): kin.top_fk_joints(q[:, 3:])[2],
        ("top_fk_joints", "seed"): kin.top_fk_joints(q[:, 3:], seed)[2],
        "top_fk": kin.top_fk(q[:, 3:]).status,
        "top_fk_nearest": kin.top_fk(q[:, 3:], prev[:, 3:]).status,
        "top_fk6": kin.top_fk6(q[:, 3:], prev[:, 3:]).status,
        "ik": kin.ik(pose).status,
        "fk": kin.fk(q).status,
        "fk_nearest": kin.fk(q, prev).status,
        "top_fk_all": kin.top_fk_all(q[:, 3:])[2],
    }


def _shim_statuses(c, rows):
    parts = {
        "pose": rows[:, 0:6],
        "pose3": rows[:, 0:3],
        "pose_t": rows[:, 3:6],
        "q": rows[:, 6:12],
        "q3": rows[:, 6:9],
        "q_t": rows[:, 9:12],
        "prev": rows[:, 12:18],
        "prev3": rows[:, 12:15],
        "prev_t": rows[:, 15:18],
        "seed": rows[:, 18:21],
    }
    cols = [
        c.batch(name, *[None if a is None else parts[a] for a in args]).status
        for name, args in CALLS
    ]
    return np.stack(cols, -1)


@pytest.mark.skipif(SAN_CC is None, reason="no clang or gcc")
@pytest.mark.parametrize("real", ["double", "float"])
def test_sanitizers_random_and_adversarial(tmp_path, real):
    kin = Robot.default().kin
    random, special = _rows(kin, np.random.default_rng(11))
    extra = ["-DKG_USE_FLOAT", "-Wdouble-promotion"] if real == "float" else []
    exe = _build_driver(tmp_path, extra)
    got_random = _run_driver(exe, random)
    got_special = _run_driver(exe, special)
    # Every status code but AMBIGUOUS occurs (two working modes: not on these rows).
    assert set(np.unique(np.r_[got_random.ravel(), got_special.ravel()])) >= set(range(7))
    c = cbuild.load(cbuild.compile_shared(FOLDER, tmp_path / "lib", real=real), "paper_table1")
    for rows, got in ((random, got_random), (special, got_special)):
        ref = _shim_statuses(c, rows)
        assert np.array_equal(got, ref), np.argwhere(got != ref)[:10]
    if real == "double":
        # The same statuses as NumPy. Top FK from an estimate (top_fk_joints) is a
        # search: on arbitrary actuator sets the two may end in different places
        # (cbuild.SEARCHES), so it is compared on the special rows (home actuators with
        # 1-3 entries replaced) and on random rows whose actuators are the IK of a pose.
        ik_rows = np.isfinite(
            cbuild.random_inputs(kin, np.random.default_rng(11), 1500)["q_of_pose"]
        ).all(-1)
        for rows, got, search_ok in ((random, got_random, ik_rows), (special, got_special, None)):
            ref = _numpy_statuses(kin, rows)
            for col, (name, args) in enumerate(CALLS):
                key = name if name != "top_fk_joints" else (name, args[1])
                if key not in ref:
                    continue
                mask = slice(None)
                if search_ok is not None and name in cbuild.SEARCHES:
                    mask = search_ok
                bad = np.flatnonzero(got[mask, col] != ref[key][mask])
                assert bad.size == 0, (
                    name,
                    args,
                    rows[mask][bad[:3]].tolist(),
                    got[mask, col][bad[:3]],
                    ref[key][mask][bad[:3]],
                )
    # A NaN pose coordinate is BAD_INPUT for its module's IK (the whole-robot IK may
    # report the other module's failure first: the bottom is checked first).
    assert np.all(got_special[np.isnan(special[:, 0:3]).any(-1), 0] == 1)
    assert np.all(got_special[np.isnan(special[:, 3:6]).any(-1), 4] == 1)
    assert np.all(got_special[np.isnan(special[:, 6:9]).any(-1), 1] == 1)  # bottom_fk
    assert np.all(got_special[np.isnan(special[:, 9:12]).any(-1), 8] == 1)  # top_fk
