"""The encoder model and the pose sensitivity per count (kinegen.encoders).

Compared against: hand-computed counts; the FK itself (perturb the actuators by
counts and solve again, numerically) for the Jacobian-based sensitivities.
"""

import itertools
import math

import numpy as np
import pytest

from kinegen import encoders as enc


def test_resolution_and_counts_by_hand():
    e = enc.EncoderModel()
    np.testing.assert_allclose(e.resolution, [1e-3] * 3 + [2 * math.pi / 2**17] * 3)
    q = np.array([1.0004, -2.0006, 0.0, 0.5 * 2 * math.pi / 2**17 * 0.99, -1.0, 0.0])
    counts = e.counts(q)
    assert counts.tolist()[:4] == [1000, -2001, 0, 0]
    assert counts[4] == round(-1.0 / (2 * math.pi / 2**17))  # -20861
    read = e.read(q)
    assert (np.abs(read - q) <= e.resolution / 2 + 1e-15).all()


def test_noise_is_seeded_and_has_the_requested_spread():
    e = enc.EncoderModel(noise_counts=2.0, seed=7)
    q = np.zeros((20000, 6))
    a, b = e.counts(q), enc.EncoderModel(noise_counts=2.0, seed=7).counts(q)
    np.testing.assert_array_equal(a, b)
    # rounding N(0, 2) adds 1/12 count^2 of variance
    assert abs(a.std() - math.sqrt(4.0 + 1.0 / 12.0)) < 0.05


def test_bad_encoder_settings_are_named():
    with pytest.raises(ValueError, match="linear encoder resolution"):
        enc.EncoderModel(linear_mm_per_count=0.0)
    with pytest.raises(ValueError, match="counts per revolution"):
        enc.EncoderModel(rotary_counts_per_rev=0)
    with pytest.raises(ValueError, match="noise"):
        enc.EncoderModel(noise_counts=-1.0)
    with pytest.raises(ValueError, match="finite"):
        enc.EncoderModel().read(np.array([0.0, 0.0, np.nan, 0.0, 0.0, 0.0]))


def _poses(robot, rng, n):
    lo, hi = enc.SAMPLE_BOX[:, 0], enc.SAMPLE_BOX[:, 1]
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    p = mid + 0.5 * half * (2 * rng.random((4 * n, 6)) - 1)  # away from the edges
    ok = robot.ik(p, check=False).status == 0
    return p[ok][:n]


def test_per_count_bound_matches_fk_of_perturbed_readings(robot, rng):
    e = enc.EncoderModel()  # 1 um, 2^17/rev: second-order terms ~1e-4 of first-order ones
    res = e.resolution
    for pose in _poses(robot, rng, 4):
        q = robot.ik(pose)
        j_pose, j_twist, _ = robot.jacobian(q, pose)
        # one count on one encoder: the FK's change is the Jacobian column
        for k in range(6):
            dq = np.zeros(6)
            dq[k] = res[k]
            moved = robot.fk(q + dq, previous=pose)
            col = j_pose[:, k] * res[k]  # second-order terms are ~ a count smaller
            np.testing.assert_allclose(moved - pose, col, rtol=0, atol=1e-3 * np.abs(col).max())
        # every sign pattern of one count: the worst FK change is the bound
        worst, tip_worst = np.zeros(6), 0.0
        for signs in itertools.product((-1.0, 1.0), repeat=6):
            moved = robot.fk(q + np.array(signs) * res, previous=pose)
            worst = np.maximum(worst, np.abs(moved - pose))
            tip = np.linalg.norm(robot.needle_tip(moved) - robot.needle_tip(pose))
            tip_worst = max(tip_worst, tip)
        np.testing.assert_allclose(worst, enc.pose_per_count(j_pose, res), rtol=2e-3)
        bound = enc.tip_per_count(j_twist, res)
        assert tip_worst <= bound * 1.005 and tip_worst > 0.3 * bound


def test_workspace_sensitivity_at_home_by_hand(robot):
    s = enc.workspace_sensitivity(robot, enc.EncoderModel(), n=2000)
    # at home p_y moves exactly with the three sliders' mean: J row (0, 0.5... ) sums to 1
    assert s["p_y"]["home"] == pytest.approx(1e-3, rel=1e-9)
    assert s["samples"] > 200
    for name in ("p_x", "q_z", "psi_x", "tip"):
        v = s[name]
        assert 0 < v["median"] <= v["p99"] <= v["max"]
