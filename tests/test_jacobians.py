"""Velocity Jacobians against central finite differences of the FK and of T_sc."""

import numpy as np

from kinegen import reference as ref


def _fd(f, x, h):
    cols = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = h
        cols.append((f(x + e) - f(x - e)) / (2 * h))
    return np.stack(cols, -1)


def test_pose_jacobian_matches_fk_differences(any_robot, rng):
    r = any_robot
    for pose in ref.sample_poses(r, 15, rng):
        q = r.ik(pose)
        j_pose, _, dets = r.jacobian(q, pose)
        h = np.r_[1e-4, 1e-4, 1e-4, 1e-6, 1e-6, 1e-6]
        num = np.column_stack(
            [
                (r.fk(q + e, previous=pose) - r.fk(q - e, previous=pose)) / (2 * e.sum())
                for e in np.diag(h)
            ]
        )
        assert np.abs(j_pose - num).max() < 1e-5 * max(1.0, np.abs(num).max())
        assert np.all(dets != 0)


def test_twist_jacobian_matches_transform_differences(robot, rng):
    for pose in ref.sample_poses(robot, 10, rng):
        q = robot.ik(pose)
        _, j_twist, _ = robot.jacobian(q, pose)
        h = 1e-6
        for k in range(6):
            e = np.zeros(6)
            e[k] = h
            plus, minus = robot.fk(q + e, previous=pose), robot.fk(q - e, previous=pose)
            Tp, Tm, T = robot.transform(plus), robot.transform(minus), robot.transform(pose)
            w_hat = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T[:3, :3].T
            omega = np.array([w_hat[2, 1], w_hat[0, 2], w_hat[1, 0]])
            v = (robot.needle_tip(plus) - robot.needle_tip(minus)) / (2 * h)
            assert np.abs(j_twist[:3, k] - omega).max() < 1e-6
            assert np.abs(j_twist[3:, k] - v).max() < 1e-5 * max(1.0, np.abs(v).max())
