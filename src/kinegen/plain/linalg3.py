"""3x3 linear algebra on stacks: Cramer solves and the inf-norm of the inverse.

Faster than LAPACK on large batches of 3x3 systems; singular rows give inf or NaN
(the callers test for them).
"""

import numpy

EPS = numpy.finfo(float).eps  # machine epsilon of float64


def solve3(J, b):
    """x = J^-1 b for stacks of 3x3 systems, by Cramer's rule (faster than LAPACK here)."""
    c0, c1, c2 = J[..., :, 0], J[..., :, 1], J[..., :, 2]

    def det3(x, y, z):
        return (
            x[..., 0] * (y[..., 1] * z[..., 2] - y[..., 2] * z[..., 1])
            - x[..., 1] * (y[..., 0] * z[..., 2] - y[..., 2] * z[..., 0])
            + x[..., 2] * (y[..., 0] * z[..., 1] - y[..., 1] * z[..., 0])
        )

    # A nearly singular or huge J (det ~ 1e-300, entries ~ 1e200) overflows: the callers
    # test the step's finiteness.
    with numpy.errstate(divide="ignore", invalid="ignore", over="ignore"):
        det = det3(c0, c1, c2)
        return numpy.stack([det3(b, c1, c2), det3(c0, b, c2), det3(c0, c1, b)], -1) / det[..., None]


def inv_norm3(J):
    """||J^-1||_inf of stacks of 3x3 J (largest row sum of |adj J| / |det J|); inf where
    J is singular or not finite. The inverse's columns are the rows' cross products."""
    r0, r1, r2 = J[..., 0, :], J[..., 1, :], J[..., 2, :]
    with numpy.errstate(divide="ignore", invalid="ignore", over="ignore"):
        cols = numpy.stack([numpy.cross(r1, r2), numpy.cross(r2, r0), numpy.cross(r0, r1)], -1)
        det = (r0 * cols[..., :, 0]).sum(-1)
        norm = numpy.abs(cols).sum(-1).max(-1) / numpy.abs(det)
    return numpy.where((det != 0.0) & numpy.isfinite(det), norm, numpy.inf)
