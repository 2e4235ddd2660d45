"""IK then FK over random reachable poses, checked against the independent model.

Compares: the generated NumPy IK/FK with each other, and both with kinegen.reference
(ROBOT.md's geometry written out by hand). The paper reports 0.322 mm / 0.393 deg.
"""

import numpy as np
import pytest

from kinegen import reference as ref
from kinegen.plain.top_terms import top_pose6_principal


def test_ik_then_fk_recovers_10000_poses(robot, rng):
    pose = ref.sample_poses(robot, 10000, rng)
    q = robot.ik(pose)
    back = robot.fk(q)
    err = np.abs(back - pose)
    assert err[:, [0, 1, 3]].max() <= 1e-9  # mm
    assert err[:, [2, 4, 5]].max() <= 1e-9  # rad


def test_fk_with_previous_recovers_poses(robot, rng):
    """fk(q, previous) is the mode nearest previous (ROBOT.md's metric) among all modes.

    The pose itself is one mode; where another lies nearer the noisy previous state (two
    modes closer than the noise, near a type-II singularity) that one is right. So: the
    answer closes the loops of the independent model, is no farther from previous than
    the pose, and is the pose in all but a few rows.
    """
    pose = ref.sample_poses(robot, 2000, rng)
    q = robot.ik(pose)
    nearby = pose + rng.normal(scale=[1.0, 1.0, 0.01, 1.0, 0.01, 0.01], size=pose.shape)
    back = robot.fk(q, previous=nearby)
    kin, g = robot.kin, robot.geometry

    def dist(a, b):
        six = [top_pose6_principal(kin, x[:, 3:]) for x in (a, b)]  # as top_fk's choice
        return kin.bottom_distance(a[:, :3], b[:, :3]) + kin.top_distance(*six)

    assert (dist(back, nearby) <= dist(pose, nearby) + 1e-9).all()
    same = np.abs(back - pose).max(-1) <= 1e-9
    assert same.mean() > 0.99
    for qi, bi in zip(q[~same], back[~same], strict=True):
        # The answer's passive angles and six pose values (maybe outside the working
        # mode, where the closed-form IK does not apply) close the independent model.
        modes = kin.top_fk_modes(qi[3:])
        k = np.nanargmin(np.abs(modes.poses - bi[3:]).max(-1))
        legs = ref.leg_points(g, qi[3:], modes.theta2[k])
        assert np.abs(legs - ref.platform_points(g, modes.pose6[k])).max() < 1e-8
        assert np.abs(ref.bottom_residuals(g, qi[:3], bi[:3])).max() < 1e-9


def test_ik_satisfies_the_independent_model(any_robot, rng):
    robot = any_robot
    g = robot.geometry
    pose = ref.sample_poses(robot, 300, rng)
    q = robot.ik(pose)
    six = np.column_stack([robot.parasitic(pose)[:, :2], pose[:, 3:], robot.parasitic(pose)[:, 2]])
    full = robot.kin.top_ik_full(pose[:, 3:]).value
    for qi, pi, si, th in zip(q, pose, six, full, strict=True):
        assert np.abs(ref.bottom_residuals(g, qi[:3], pi[:3])).max() < 1e-9
        legs = ref.leg_points(g, th[:3], th[3:])
        plat = ref.platform_points(g, si)
        assert np.abs(legs - plat).max() < 1e-9  # the loop closes (Eq. 16)
        assert np.abs(ref.leg_plane_offsets(plat, g)).max() < 1e-9  # parasitic terms right


@pytest.mark.parametrize("which", ["asymmetric", "per_leg"])
def test_second_geometry_round_trip(which, asym_robot, per_leg_robot, rng):
    r = asym_robot if which == "asymmetric" else per_leg_robot
    pose = ref.sample_poses(r, 3000, rng)
    back = r.fk(r.ik(pose))
    assert np.abs(back - pose).max() <= 1e-9
    g = r.geometry
    q = r.ik(pose[:50])
    for qi, pi in zip(q, pose[:50], strict=True):
        assert np.abs(ref.bottom_residuals(g, qi[:3], pi[:3])).max() < 1e-9


def test_long_batches_run_in_blocks_with_the_same_answers(robot, rng, monkeypatch):
    """Batches beyond BLOCK_ROWS are solved block by block (plain.results.in_blocks): the
    answers, statuses and shapes must be those of separate calls on small slices, also
    with a (..., 6) batch shape and a single previous pose broadcast over all rows."""
    kin = robot.kin
    # Blocks of 2,000 rows instead of 16,384: the same code path at an eighth of the rows
    # (the slices below stay under a block, so they are solved in one piece).
    monkeypatch.setattr(kin, "BLOCK_ROWS", 2000)
    n = 2 * kin.BLOCK_ROWS + 123  # three blocks, the last one short
    pose = ref.sample_poses(robot, n, rng)
    pose[::97, 3] = 1e4  # some unreachable rows, so statuses differ between rows
    whole = kin.ik(pose)
    parts = [kin.ik(pose[i : i + 1000]) for i in range(0, n, 1000)]
    for field in ("value", "status", "leg", "limit"):
        np.testing.assert_array_equal(
            getattr(whole, field), np.concatenate([getattr(r, field) for r in parts])
        )
    ok = whole.status == 0
    assert ok.sum() > kin.BLOCK_ROWS
    m = ok.sum() // 2 * 2
    q = whole.value[ok][:m].reshape(2, m // 2, 6)
    fk = kin.fk(q)  # the working mode: every row must come back
    assert fk.value.shape == q.shape and fk.status.shape == q.shape[:-1]
    assert np.abs(fk.value.reshape(-1, 6) - pose[ok][:m]).max() <= 1e-9
    # A single previous pose broadcast over the blocks: as separate calls on slices.
    near = kin.fk(q, previous=robot.home)
    flat = q.reshape(-1, 6)
    parts = [kin.fk(flat[i : i + 1000], previous=robot.home) for i in range(0, m, 1000)]
    status = np.concatenate([r.status for r in parts])
    np.testing.assert_array_equal(near.status.reshape(status.shape), status)
    # Values to 1e-10, not bit for bit: NumPy's complex multiply is not commutative to
    # the last bit (a*b != b*a in 1 of 3 elements), and its temporary elision (operands
    # >= 256 KiB, here a 2,000-row block but not a 1,000-row slice) turns s * (...) into
    # an in-place (...) *= s inside the top resultant's Sylvester values.
    value = np.concatenate([r.value for r in parts])
    np.testing.assert_allclose(near.value.reshape(value.shape), value, rtol=0, atol=1e-10)
