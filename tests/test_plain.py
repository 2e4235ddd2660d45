"""The plain solver modules on their own, against independent computations.

The generated NumPy module holds only kernels and constants and binds these modules'
solvers to them; the suite tests the solvers through it. Here the geometry-free helpers
are compared with NumPy's LAPACK and numpy.roots, and the binding itself is checked.
"""

import inspect

import numpy as np
import pytest

from kinegen import plain
from kinegen.plain import linalg3, results, roots, whole_robot


def test_solve3_and_inv_norm3_match_lapack(rng):
    J = rng.normal(size=(500, 3, 3)) + 3.0 * np.eye(3)
    b = rng.normal(size=(500, 3))
    want = np.linalg.solve(J, b[..., None])[..., 0]
    assert np.abs(linalg3.solve3(J, b) - want).max() < 1e-12
    inv = np.abs(np.linalg.inv(J)).sum(-1).max(-1)
    assert np.abs(linalg3.inv_norm3(J) / inv - 1.0).max() < 1e-12


def test_inv_norm3_is_inf_where_singular():
    J = np.array([[[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 0.0]], np.full((3, 3), np.nan)])
    assert np.isinf(linalg3.inv_norm3(J)).all()


def test_real_roots_match_numpy_roots(rng):
    coeffs = rng.normal(size=(200, 5))
    got = roots.real_roots(coeffs, 1e-6)
    assert got.shape == (200, 5)  # degree 4 + the slot of a root at infinity
    for c, r in zip(coeffs, got, strict=True):
        ev = np.roots(c)
        want = np.sort(ev[np.abs(ev.imag) <= 1e-6 * (1 + np.abs(ev.real))].real)
        assert np.allclose(np.sort(r[np.isfinite(r)]), want, atol=1e-9)


def test_real_roots_vanishing_lead_gives_the_root_at_infinity():
    got = roots.real_roots(np.array([[0.0, 0.0, 1.0, -3.0, 2.0]]), 1e-6)[0]  # t^2 - 3t + 2
    assert np.isinf(got[4]) and np.allclose(np.sort(got[np.isfinite(got)]), [1.0, 2.0])


def test_flag_keeps_the_first_cause():
    status, leg, limit = results.new_status((3,))
    results.flag(status, leg, limit, np.array([True, False, True]), results.SINGULAR, 2)
    results.flag(status, leg, limit, np.array([True, True, False]), results.BAD_INPUT)
    assert status.tolist() == [results.SINGULAR, results.BAD_INPUT, results.SINGULAR]
    assert leg.tolist() == [2, 0, 2]


def test_wrap_is_half_open(rng):
    a = rng.uniform(-50, 50, 1000)
    w = results.wrap(a)
    assert (w >= -np.pi).all() and (w < np.pi).all()
    assert np.allclose(np.cos(w), np.cos(a)) and np.allclose(np.sin(w), np.sin(a))


def test_in_blocks_equals_one_call(rng):
    def solver(x, previous):
        value = x * 2.0 + (0.0 if previous is None else previous)
        status = (x[..., 0] > 0).astype(np.int64)
        return results.finish(value, status, status * 2, status * 3)

    x, prev = rng.normal(size=(2, 5, 6)), rng.normal(size=(5, 6))
    one = results.in_blocks(solver, x, prev, "f", "x", 1000)
    blocks = results.in_blocks(solver, x, prev, "f", "x", 3)
    for a, b in zip(one, blocks, strict=True):
        assert a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def test_bind_drops_kin_and_keeps_the_doc():
    seen = []

    def solver(kin, x, flag=False):
        """Doc."""
        seen.append(kin)
        return x

    bound = plain.bind("K", solver)
    assert bound(1, flag=True) == 1 and seen == ["K"]
    assert list(inspect.signature(bound).parameters) == ["x", "flag"]
    assert bound.__doc__ == "Doc." and bound.__name__ == "solver"


def test_kernels_view_is_live():
    namespace = {"A": 1}
    view = plain.Kernels(namespace)
    namespace["A"] = 2
    assert view.A == 2


@pytest.mark.parametrize("name", ["ik", "fk", "jacobian", "parasitic"])
def test_generated_module_binds_the_plain_solvers(robot, name):
    f = getattr(robot.kin, name)
    assert f.__doc__ == getattr(whole_robot, name).__doc__
    assert "kin" not in inspect.signature(f).parameters


def test_generated_module_defines_only_kernels(robot):
    """Every function the template defines is a derived kernel (its doc counts its
    operations) or the stacking helper: the solvers live in kinegen.plain."""
    kin = robot.kin
    own = [v for v in vars(kin).values() if inspect.isfunction(v) and v.__module__ == kin.__name__]
    assert own, "no kernels found"
    assert all(f.__name__ == "_stack" or "Operations:" in (f.__doc__ or "") for f in own)
