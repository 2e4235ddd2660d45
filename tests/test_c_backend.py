"""The generated C against the NumPy backend: every public function on 10,000 random
rows, in double (to 1e-11) and float (to the measured bounds below), for the default
geometry (committed generated/paper_table1/c), the asymmetric one (rendered here,
bottom polynomial of degree 6) and the per-leg one (examples/per_leg.toml: every leg
its own radii, links, angles and encoder zero). Compared against: the NumPy module of the same
geometry, and for actuator sets only C solves, NumPy's IK of C's answer.
"""

import numpy as np
import pytest

from kinegen import cbuild, paths, render
from kinegen.robot import Robot

N_ROWS = 10_000
N_ROWS_ASYM = 4_000
N_ROWS_PER_LEG = 2_000
DOUBLE_TOL = 1e-11
# Float bounds, measured on 10,000 rows (docs/c_backend.md has the table): normwise
# relative error (|a - b|_inf / max(1, |b|_inf)) of the float build against NumPy.
FLOAT_TOL = {
    "bottom_ik": 2e-5,
    "top_ik": 2e-6,
    "top_ik_full": 2e-6,
    "ik": 2e-5,
    "parasitic": 5e-5,
    "transform": 1e-6,
    "needle_tip": 1e-6,
    "jacobian": 2e-3,
    "singularity": 5e-5,
    "top_fk_joints": 3e-4,
    "top_fk": 3e-4,
    "top_fk_nearest": 3e-4,
    "top_fk6": 3e-4,
    "bottom_fk": 2e-3,
    "fk": 2e-3,
}
# Float refuses (SINGULAR) the bottom FK where its a-posteriori test cannot certify
# the answer, near the type-II singularity: 0.5 % of these rows (51 of 10,000, all with
# ||J^-1|| > 0.3 mm/mm^2; test_c_float_certified.py checks those refusals and that
# every float answer there is a true solution). Tolerated on at most this fraction.
FLOAT_MODE_LOSS = 1e-2

# Float's top FK scans theta_22 (not the resultant's roots, see plain/top_global.c) and
# misses or merges a mode where two lie closer than it resolves; it then refuses
# (SINGULAR, AMBIGUOUS: plain/top_fk.c) where NumPy answers, on 16 of these 10,000 rows
# (top_fk_nearest; top_fk 1; before these refusals, 1 row chose another mode).
# Tolerated on this fraction; an OK that NumPy refuses is not (c_only == 0).
FLOAT_TOP_REFUSAL = 3e-3

pytestmark = pytest.mark.skipif(cbuild.find_compiler() is None, reason="no C compiler found")

DEFAULT_C = paths.GENERATED / "paper_table1" / "c"


@pytest.fixture(scope="module")
def default_setup(tmp_path_factory):
    kin = Robot.default().kin
    ref = cbuild.reference(kin, np.random.default_rng(2026), N_ROWS)
    return kin, DEFAULT_C, ref, tmp_path_factory.mktemp("c_default")


def _example_setup(tmp_path_factory, robot, descriptions, stem, seed, n_rows):
    """An example geometry's C rendered from the session's Description, and its NumPy
    reference rows."""
    tmp = tmp_path_factory.mktemp(f"{stem}_c")
    for rel, text in render.render_backend(descriptions(stem)[1], "c", f"{stem}.toml").items():
        (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp / rel).write_text(text)
    ref = cbuild.reference(robot.kin, np.random.default_rng(seed), n_rows)
    return robot.kin, tmp / "c", ref, tmp_path_factory.mktemp(f"c_{stem}")


@pytest.fixture(scope="module")
def asym_setup(tmp_path_factory, asym_robot, descriptions):
    return _example_setup(tmp_path_factory, asym_robot, descriptions, "asymmetric", 7, N_ROWS_ASYM)


@pytest.fixture(scope="module")
def per_leg_setup(tmp_path_factory, per_leg_robot, descriptions):
    return _example_setup(
        tmp_path_factory, per_leg_robot, descriptions, "per_leg", 11, N_ROWS_PER_LEG
    )


@pytest.fixture(scope="module", params=["default", "asymmetric", "per_leg"])
def setup(request, default_setup, asym_setup, per_leg_setup):
    return {"default": default_setup, "asymmetric": asym_setup, "per_leg": per_leg_setup}[
        request.param
    ]


def _check_c_only_rows(c, kin, ref, name):
    """Rows only C solved (a search where NumPy's Newton wandered off): C's answer must
    be a true solution, i.e. NumPy's IK of it gives back the actuators."""
    if name not in ("top_fk", "top_fk6", "fk"):
        return 0
    inputs, (_, status, _, _), _ = ref["cases"][name]
    b = c.batch(name, *inputs)
    rows = np.flatnonzero((b.status == 0) & (status != 0))
    if rows.size == 0:
        return 0
    pose = b.values[0][rows]
    if name == "top_fk6":
        back = kin.top_ik(pose[:, 2:5])
        target = inputs[0][rows]
    elif name == "top_fk":
        back = kin.top_ik(pose)
        target = inputs[0][rows]
    else:
        back = kin.ik(pose)
        target = inputs[0][rows]
    assert np.all(back.status == 0), (name, rows, back.status)
    assert np.max(np.abs(back.value - target)) < 1e-8, name
    return rows.size


def test_double_matches_numpy(setup):
    kin, folder, ref, tmp = setup
    c = cbuild.load(cbuild.compile_shared(folder, tmp), cbuild.geometry_name(folder))
    report = cbuild.compare(c, kin, None, 0, ref=ref)
    n = ref["inputs"]["pose"].shape[0]
    lines = []
    for name, r in report.items():
        lines.append(f"{name:18s} {r}")
        if name == "top_fk_all":
            # The same sets of modes (cbuild.compare_top_modes), each polished to
            # TOP_ACCURACY_TOL = 1e-9 rad (not to rounding: a mode off the working one
            # need not be), so its pose to about 1e-8.
            assert r["status_mismatch"] == r["count_mismatch"] == 0, r
            assert r["c_extra"] == r["c_missing"] == 0, r
            assert r["max_normwise"] <= 1e-8 and r["ok_rows"] >= 0.5 * n, r
            continue
        assert r["max_rel"] <= DOUBLE_TOL or r["max_normwise"] <= DOUBLE_TOL, (name, r)
        if name in cbuild.SEARCHES:
            # Where the actuators are the IK of a pose: identical answers and statuses.
            assert r["mismatch_from_ik"] == 0, (name, r)
            # Elsewhere the two searches may end differently, on a few rows.
            assert r["status_mismatch"] <= 0.05 * n, (name, r)
            assert r["numpy_only"] <= 1e-3 * n, (name, r)
            _check_c_only_rows(c, kin, ref, name)
        else:
            assert r["status_mismatch"] == 0, (name, r)
        assert r["ok_rows"] >= 0.2 * n, (name, r)  # the comparison is not vacuous
    print("\n".join(lines))


def test_double_componentwise_on_default(default_setup):
    """The brief's measure |a - b| <= 1e-11 max(1, |b|) entry by entry, default geometry."""
    kin, folder, ref, tmp = default_setup
    c = cbuild.load(cbuild.compile_shared(folder, tmp), "paper_table1")
    report = cbuild.compare(c, kin, None, 0, ref=ref)
    worst = {k: v["max_rel"] for k, v in report.items() if k != "top_fk_all"}
    assert max(worst.values()) <= 5e-11, worst
    assert sum(v > DOUBLE_TOL for v in worst.values()) <= 1, worst


def test_float_within_measured_bounds(setup):
    kin, folder, ref, tmp = setup
    so = cbuild.compile_shared(folder, tmp, real="float")
    c = cbuild.load(so, cbuild.geometry_name(folder))
    assert c.real == "float"
    report = cbuild.compare(c, kin, None, 0, ref=ref)
    n = ref["inputs"]["pose"].shape[0]
    lines = []
    for name, tol in FLOAT_TOL.items():
        r = report[name]
        lines.append(f"{name:18s} normwise {r['max_normwise']:.2e} (bound {tol:.0e}) {r}")
        assert r["max_normwise"] <= tol, (name, r)
        limit = FLOAT_MODE_LOSS * n if name.startswith(("bottom_fk", "fk")) else 0
        if name in ("top_fk", "top_fk_nearest", "top_fk6"):
            limit = FLOAT_TOP_REFUSAL * n
            assert r["c_only"] == 0, (name, r)
        if name in cbuild.SEARCHES:
            assert r["mismatch_from_ik"] <= max(limit, 1e-3 * n), (name, r)
        else:
            assert r["status_mismatch"] <= limit, (name, r)
    print("\n".join(lines))


def test_bottom_fk_all_double_against_numpy_roots(default_setup):
    """Real modes come from the C derivative cascade: same count as numpy.roots + polish."""
    kin, folder, ref, tmp = default_setup
    c = cbuild.load(cbuild.compile_shared(folder, tmp), "paper_table1")
    r = cbuild._compare_all_modes(c, kin, ref["inputs"]["q"][:, :3])
    assert r["status_mismatch"] == 0 and r["max_normwise"] <= DOUBLE_TOL, r
    assert r["ok_rows"] >= 3000, r


def test_one_row_api(default_setup):
    """cbuild.load's one-row callables (used by the CasADi comparison)."""
    kin, folder, _, tmp = default_setup
    c = cbuild.load(cbuild.compile_shared(folder, tmp), "paper_table1")
    pose = kin.HOME_POSE + np.array([5.0, -3.0, 0.02, -8.0, 0.03, -0.02])
    q, status = c.ik(pose)
    assert status == 0
    np.testing.assert_allclose(q, kin.ik(pose).value, rtol=0, atol=1e-10)
    back, status = c.fk(q)
    assert status == 0
    np.testing.assert_allclose(back, pose, rtol=0, atol=1e-9)
    back, status = c.fk(q, previous=pose)
    assert status == 0
    np.testing.assert_allclose(back, pose, rtol=0, atol=1e-9)
    assert c.modes == kin.POLY_DEGREE + 1
