"""The NumPy top_fk_all pipeline (flat over real roots, issue 8's speed part), each test
naming its reference.

- Completeness in a batch (the context rounding lives in: a root in a tight cluster
  moves with the batch's rounding) against scipy.optimize.root from a grid of starts,
  on the whole workspace (uniform, low q_z, tilt and cone edges, type-II) and on hard
  rows (tight root clusters, 12-16 modes).
- Soundness of every listed mode on a larger whole-workspace batch: the independent
  model's loop closure, distinct modes, the stated accuracy.
- The pieces: the expanded Sylvester determinant against numpy.linalg.det, the
  deduplication against a brute-force pairwise one, the step cap at a fold start.
"""

import numpy as np
import pytest

from kinegen import reference as ref
from kinegen.plain import top_global
from kinegen.plain.results import wrap

# theta_i1 whose polynomial has tight root clusters: a mode there was missed by the
# previous pipeline (default: 7 of the 8 scipy modes) or, in one batch's rounding, by
# the new one before Newton's step was capped (asymmetric).
HARD = {  # a case that once lost a mode, per geometry (the per-leg one has none recorded)
    "paper_table1": [[-1.4043264761785879, -0.8113577619805806, -1.4079780853248112]],
    "asymmetric": [[-1.0750989247922647, -0.16722791655311808, -1.0650175083389581]],
}
MANY_MODES = [  # 16, 16, 14, 12 real modes on the default geometry (test_top_fk_global)
    [-1.64901393, -1.37915456, -1.34362696],
    [-1.51550151, -1.31966116, -1.15092633],
]
REGIONS = ("uniform", "low", "tilt", "cone", "singular")


def _gap(a, b):
    """Largest distance (max over angles, wrapped) from a row of a to the nearest of b."""
    if len(a) == 0:
        return 0.0
    d = np.abs((a[:, None] - b[None] + np.pi) % (2 * np.pi) - np.pi).max(-1)
    return d.min(-1).max()


def _whole_workspace(robot, rng, per_region):
    kin = robot.kin
    pose = np.concatenate([ref.sample_top_workspace(robot, per_region, rng, r) for r in REGIONS])
    return kin.top_ik(pose).value


def test_fk_all_in_a_batch_finds_every_scipy_mode(any_robot, rng):
    kin, g = any_robot.kin, any_robot.geometry
    checked = _whole_workspace(any_robot, rng, 3)
    checked = np.concatenate([checked, np.reshape(HARD.get(g.name, []), (-1, 3))])
    if g.name == "paper_table1":
        checked = np.concatenate([checked, MANY_MODES])
    filler = _whole_workspace(any_robot, rng, 100)
    batch = np.concatenate([filler[:250], checked, filler[250:]])
    modes = kin.top_fk_modes(batch)
    counts = []
    for k, th1 in enumerate(checked):
        row = 250 + k
        ours = modes.theta2[row][modes.valid[row]]
        theirs = ref.scipy_top_modes(g, th1, grid=4)
        assert modes.status[row] == 0 and len(theirs) > 0
        assert _gap(theirs, ours) < 1e-7, f"row {k}: a scipy mode is missing"
        counts.append(len(ours))
    if g.name == "paper_table1":
        assert counts[-2:] == [16, 12]


def test_every_listed_mode_closes_in_the_independent_model(any_robot, rng):
    """No mode that is not one: closure, distinctness and accuracy of each slot."""
    kin, g = any_robot.kin, any_robot.geometry
    th1 = _whole_workspace(any_robot, rng, 60)
    modes = kin.top_fk_modes(th1)
    assert (modes.status == 0).all() and (modes.valid.sum(-1) <= kin.TOP_MODES).all()
    assert np.isnan(modes.theta2[~modes.valid]).all()
    for t1, valid, t2s, p6s in zip(th1, modes.valid, modes.theta2, modes.pose6, strict=True):
        t2s, p6s = t2s[valid], p6s[valid]
        for t2, p6 in zip(t2s, p6s, strict=True):
            closure = ref.leg_points(g, t1, t2) - ref.platform_points(g, p6)
            assert np.abs(closure).max() < 1e-8
        d = np.abs((t2s[:, None] - t2s[None] + np.pi) % (2 * np.pi) - np.pi).max(-1)
        assert (d + np.eye(len(t2s)) > kin.TOP_DEDUPE_TOL).all(), "a mode listed twice"
    assert (modes.accuracy[modes.valid] <= kin.TOP_ACCURACY_TOL).all()
    assert (modes.residual[modes.valid] <= kin.TOP_RESIDUAL_TOL).all()


def test_sylvester_expansion_is_the_determinant(rng):
    """Res_y of a quartic and a quadratic == numpy.linalg.det of the 6x6 Sylvester matrix."""
    r = rng.standard_normal((5, 200)) + 1j * rng.standard_normal((5, 200))
    q = rng.standard_normal((3, 200)) + 1j * rng.standard_normal((3, 200))
    got = top_global.top_sylvester_quartic_quadratic(r, q)
    for n in range(200):
        syl = np.zeros((6, 6), dtype=complex)
        for i in range(2):
            syl[i, i : i + 5] = r[::-1, n]
        for i in range(4):
            syl[2 + i, i : i + 3] = q[::-1, n]
        want = np.linalg.det(syl)
        scale = np.abs(r[:, n]).max() ** 2 * np.abs(q[:, n]).max() ** 4
        assert abs(got[n] - want) <= 1e-13 * scale


def test_dedupe_rows_against_pairwise_comparison(rng):
    """top_dedupe_rows == a brute-force pass (keep a candidate unless an earlier kept
    one of its row is within tol), with copies across theta = +-pi and jitter."""
    tol = 1e-7
    modes = rng.uniform(-np.pi, np.pi, (40, 3))
    modes[:5, 0] = np.pi - 1e-9  # theta_12 at the cut: copies land on both sides
    modes[5:8, 0] = modes[8:11, 0]  # distinct modes sharing theta_12 (interleaved)
    rows, theta2 = [], []
    for r in range(60):
        picks = rng.choice(len(modes), rng.integers(1, 9), replace=False)
        for m in picks:
            for _ in range(rng.integers(1, 5)):
                rows.append(r)
                jitter = rng.uniform(-0.3, 0.3, 3) * tol
                theta2.append((modes[m] + jitter + np.pi) % (2 * np.pi) - np.pi)
    order = rng.permutation(len(rows))
    rows = np.sort(np.array(rows)[order], kind="stable")
    theta2 = np.array(theta2)[order][np.argsort(np.array(rows), kind="stable")]
    keep = top_global.top_dedupe_rows(rows, theta2, tol)
    for r in np.unique(rows):
        sel = np.flatnonzero(rows == r)
        kept = theta2[sel[keep[sel]]]
        # Brute force: the distinct modes of the row, each exactly once.
        want = []
        for t in theta2[sel]:
            if not want or _gap(t[None], np.array(want)) >= tol:
                want.append(t)
        assert len(kept) == len(want)
        assert _gap(kept, np.array(want)) < tol and _gap(np.array(want), kept) < tol


def test_capped_newton_leaves_a_fold_start(asym_robot):
    """A root in a tight cluster, off by 8e-5, back-substitutes onto a fold of D_12 and
    D_23 (both theta_12 and both theta_32 branches meet, J is singular): the capped
    step reaches the mode scipy finds there, the full step does not (it wandered)."""
    kin, g = asym_robot.kin, asym_robot.geometry
    th1 = np.array(HARD["asymmetric"][0])
    c1, s1 = np.cos(th1)[None], np.sin(th1)[None]
    m12, m13, m23 = kin.top_pair_forms(c1, s1)
    theta22 = kin.TOP_OFFSET + 2.0 * np.arctan(np.array([-0.246152808822]))
    cand, _ = top_global.top_back_substitute(theta22, m12, m13, m23)
    start = cand[0, :1]
    args = (kin.TOP_POLISH_MAX_ITER + 1, kin.TOP_RESIDUAL_TOL, kin.TOP_ACCURACY_TOL)
    polish = top_global.top_polish
    out, _, _, ok = polish(kin.top_constraints_trig, c1, s1, start, *args, kin.TOP_STEP_MAX)
    theirs = ref.scipy_top_modes(g, th1, grid=4)
    nearest = theirs[np.argmin(np.abs(theirs - start).max(-1))]
    assert ok[0] and np.abs(wrap(out[0]) - nearest).max() < 1e-9
    assert np.abs(nearest - start[0]).max() < 1e-2
    full, _, _, ok = polish(kin.top_constraints_trig, c1, s1, start, *args, np.inf)
    assert not ok[0] or np.abs(wrap(full[0]) - nearest).max() > 1e-3


@pytest.mark.parametrize("shape", [(0, 3), (3,), (2, 3, 3)])
def test_fk_all_shapes(robot, shape):
    kin = robot.kin
    theta1 = np.broadcast_to(robot.ik(robot.home)[3:], shape)
    poses, valid, status = kin.top_fk_all(theta1)
    assert poses.shape == shape[:-1] + (kin.TOP_MODES, 3)
    assert valid.shape == shape[:-1] + (kin.TOP_MODES,) and status.shape == shape[:-1]
    assert (status == 0).all() and (valid.sum(-1) >= 1).all()


# A cluster of four roots of P (eigenvalues -0.7864, -0.7832 +- 0.0021i, -0.7795): the
# working mode's root, -0.7840, lies between the split pair's values, and top_fk said
# WRONG_MODE for a pose that exists (found by the C double build, scipy confirms); with
# previous 0.03 from it, fk returned another mode 0.3 away, status OK.
CLUSTER = [0.11238285, 0.11238799, -0.07930153]


def test_a_mode_inside_a_root_cluster_is_found(robot):
    """Against scipy from a grid of starts: every mode listed, the working one chosen,
    and the nearest of previous is the one near it (not a farther mode)."""
    kin, g = robot.kin, robot.geometry
    th1 = np.array(CLUSTER)
    want = np.array(ref.scipy_top_modes(g, th1))
    got = kin.top_fk_modes(th1)
    assert _gap(want, got.theta2[got.valid]) < 1e-6
    r = kin.top_fk(th1)
    assert int(r.status) == kin.OK
    true_pose = r.value
    # the working mode is a scipy mode: its joints close the independent model's loops
    six = kin.top_fk6(th1).value
    assert np.abs(ref.leg_plane_offsets(ref.platform_points(g, six))).max() < 1e-8
    r_near = kin.top_fk(th1, previous=true_pose + np.array([0.03, 0.0, 0.0]))
    assert int(r_near.status) == kin.OK and np.abs(r_near.value - true_pose).max() < 1e-8


@pytest.fixture(scope="module")
def calibrated_like(tmp_path_factory):
    """A calibrated-like geometry (every leg its own radii, links and angles, 5 mm and
    2 deg from the design: tests/calib_synth.perturb, seed 12), regenerated here."""
    import dataclasses

    from calib_synth import perturb

    from kinegen import render
    from kinegen.geometry import default_geometry
    from kinegen.robot import Robot, load_numpy_module

    g, _, _ = perturb(default_geometry(), np.random.default_rng(12), mm=5.0, deg=2.0)
    g = dataclasses.replace(g, name="calibrated_like")
    out = tmp_path_factory.mktemp("calibrated_like")
    render.generate(g, out, backends=["python"])
    return Robot(g, load_numpy_module(g, out))


def test_four_modes_in_one_run_of_unresolved_pieces(calibrated_like):
    """Four modes within 0.015 in x = tan(theta_22 / 2 - offset), P there at 1e-15 of its
    size: the run's ends and middle alone found three, and the working mode was lost
    (fk(ik(x)) WRONG_MODE); the run's sign changes (plain/bernstein._cluster_starts)
    find the fourth. Compared against: scipy from a grid of starts, and x itself."""
    kin, g = calibrated_like.kin, calibrated_like.geometry
    x = np.array([[51.25995976, -0.07948523, 0.09985976]])  # low q_z: a whole-workspace row
    th1 = kin.top_ik(x).value
    modes = kin.top_fk_modes(th1[0])
    theirs = ref.scipy_top_modes(g, th1[0], grid=4)
    assert _gap(theirs, modes.theta2[modes.valid]) < 1e-7
    got = kin.top_fk(th1)
    assert got.status[0] == 0
    np.testing.assert_allclose(got.value, x, atol=1e-9)
