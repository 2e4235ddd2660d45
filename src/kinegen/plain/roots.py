"""Real roots of batched polynomials (companion-matrix eigenvalues): the bottom FK's
degree-6 polynomial in tan(phi / 2). The top FK's roots are plain/bernstein.py's."""

import numpy


def real_roots(coeffs, imag_tol):
    """Real roots (..., n + 1) of polynomials (..., n + 1), NaN-padded.

    Eigenvalues of the batched companion matrix (what numpy.roots does per row);
    rows whose leading coefficient vanishes fall back to numpy.roots on the trimmed
    polynomial, and a vanishing leading coefficient means a root at t = inf (phi = pi),
    in the last slot.
    """
    n = coeffs.shape[-1] - 1
    flat = coeffs.reshape(-1, n + 1)
    roots = numpy.full((flat.shape[0], n + 1), numpy.nan)  # slot n: the root at infinity
    scale = numpy.abs(flat).max(-1)
    regular = numpy.abs(flat[:, 0]) > 1e-12 * scale

    def pick(ev):
        real = numpy.abs(ev.imag) <= imag_tol * (1.0 + numpy.abs(ev.real))
        return numpy.where(real, ev.real, numpy.nan)

    if regular.any():
        c = flat[regular]
        comp = numpy.zeros((c.shape[0], n, n))
        comp[:, 0, :] = -c[:, 1:] / c[:, :1]
        comp[:, numpy.arange(1, n), numpy.arange(n - 1)] = 1.0
        roots[regular, :n] = pick(numpy.linalg.eigvals(comp))
    for r in numpy.flatnonzero(~regular & (scale > 0)):
        ev = pick(numpy.roots(flat[r]).astype(complex))
        ev = ev[numpy.isfinite(ev)]
        roots[r, : ev.size] = ev
        roots[r, n] = numpy.inf
    return roots.reshape(coeffs.shape[:-1] + roots.shape[-1:])
