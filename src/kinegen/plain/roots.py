"""Real roots of batched polynomials (companion-matrix eigenvalues)."""

import numpy


def real_roots(coeffs, imag_tol, split_pairs=False):
    """Real roots (..., n) of polynomials (..., n + 1), NaN-padded.

    Eigenvalues of the batched companion matrix (what numpy.roots does per row);
    rows whose leading coefficient vanishes fall back to numpy.roots on the trimmed
    polynomial, and a vanishing leading coefficient means a root at t = inf (phi = pi).
    split_pairs: a near-real pair a +- ib is returned as a + b and a - b (a near-double
    real pair a +- d rounds to a +- i d' with d' ~ d: one Newton start per root), and
    (..., 2 n) more slots hold a +- b/2 and a +- 2b: in a cluster of three or four real
    roots the eigenvalues are only good to ~1e-3 of the cluster's width and a mode
    between the split values was missed (theta1 = (0.11238, 0.11239, -0.07930)).
    """
    n = coeffs.shape[-1] - 1
    flat = coeffs.reshape(-1, n + 1)
    roots = numpy.full((flat.shape[0], n + 1), numpy.nan)  # slot n: the root at infinity
    if split_pairs:
        roots = numpy.full((flat.shape[0], 3 * n + 1), numpy.nan)  # + the cluster starts
    scale = numpy.abs(flat).max(-1)
    regular = numpy.abs(flat[:, 0]) > 1e-12 * scale

    def pick(ev):
        real = numpy.abs(ev.imag) <= imag_tol * (1.0 + numpy.abs(ev.real))
        value = ev.real + ev.imag if split_pairs else ev.real
        out = numpy.where(real, value, numpy.nan)
        if split_pairs:  # the cluster's starts: only for pairs (imag != 0)
            pair = real & (ev.imag != 0.0)
            more = [numpy.where(pair, ev.real + f * ev.imag, numpy.nan) for f in (0.5, 2.0)]
            out = numpy.concatenate([out, *more], -1)
        return out

    if regular.any():
        c = flat[regular]
        comp = numpy.zeros((c.shape[0], n, n))
        comp[:, 0, :] = -c[:, 1:] / c[:, :1]
        comp[:, numpy.arange(1, n), numpy.arange(n - 1)] = 1.0
        picked = pick(numpy.linalg.eigvals(comp))
        roots[regular, :n] = picked[:, :n]
        roots[regular, n + 1 :] = picked[:, n:]
    for r in numpy.flatnonzero(~regular & (scale > 0)):
        ev = pick(numpy.roots(flat[r]).astype(complex))
        ev = ev[numpy.isfinite(ev)]
        free = numpy.r_[0:n, n + 1 : roots.shape[1]]  # every slot but the one at inf
        roots[r, free[: ev.size]] = ev
        roots[r, n] = numpy.inf
    return roots.reshape(coeffs.shape[:-1] + roots.shape[-1:])
