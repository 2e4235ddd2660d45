"""Real roots in [-1, 1] of batched polynomials: Bernstein subdivision (Descartes' rule).

Why not companion eigenvalues (plain.roots): numpy.linalg.eigvals of one 16x16 matrix
costs ~50 us, and neither numpy nor scipy has a batched polynomial real-root finder. Here
every step is a matrix product or an elementwise operation over the whole batch:

1. The Bernstein coefficients of P on INTERVALS equal pieces of [-1, 1] (one matrix
   product from the power coefficients). Descartes' rule in the Bernstein basis: the
   number V of sign changes of the coefficients bounds the number of roots in the
   piece from above, with the same parity. V = 0: no root; V = 1: exactly one.
2. Pieces with V >= 2 (or a coefficient within its rounding of zero) are split into
   SPLIT equal children (de Casteljau as one nonnegative matrix: stable), at most
   LEVELS times. Two kinds of "cluster" starts stand for what the pieces cannot tell
   (as the eigenvalue path's near-real pairs did): runs of pieces still unresolved at
   the last width (roots closer than it, or P at rounding level: on the default
   geometry two or three modes share nearly one theta_22 in most rows, the three legs
   alike), and pieces whose counted roots left their children (a near-real complex
   pair: a near-double root that rounding turned complex).
3. Each V = 1 piece's root by Newton with its bracket (a step leaving the bracket
   bisects), on the power form (Horner), only the open ones evaluated.

The caller (plain.top_fk) polishes every start on the loop closures themselves, which
stay well conditioned where P is not.
"""

import math

import numpy

INTERVALS = 16  # pieces of [-1, 1] at the start (width 1/8)
SPLIT = 8  # children per split piece
LEVELS = 3  # splits: the last width is 2 / (16 * 8^3) ~ 2.4e-4
NEWTON_STEPS = 40  # bound; converged roots leave the active set (mostly 4-7 steps)
# A Bernstein coefficient within SIGN_TOL x sum_m |a_m| |M_mk| (its rounding error's
# bound, with a factor in hand) of zero has no reliable sign: its piece is split on.
SIGN_TOL = 64.0 * numpy.finfo(float).eps


def _power_to_bernstein(n, a, b):
    """(n + 1, n + 1) M with Bernstein coefficients (on [a, b]) = power (lowest first) @ M."""
    w = b - a
    m = numpy.arange(n + 1)
    binom = numpy.array([[math.comb(i, j) for j in range(n + 1)] for i in range(n + 1)], float)
    # power in x -> power in t (x = a + w t): T[i, j] = C(i, j) a^(i - j) w^j
    shift = binom * numpy.power(a, numpy.maximum(m[:, None] - m[None, :], 0)) * w ** m[None, :]
    shift = numpy.tril(shift)
    # power in t -> Bernstein: b_k = sum_{j <= k} C(k, j) / C(n, j) q_j
    to_b = numpy.triu(binom.T / binom[n][:, None])
    return shift @ to_b


def _de_casteljau_split(n, c, d):
    """(n + 1, n + 1) D with the Bernstein coefficients on [c, d] = those on [0, 1] @ D."""
    b = numpy.eye(n + 1)

    def split(coef, s, left):  # coefficients of the piece [0, s] (left) or [s, 1]
        rows = [coef]
        for _ in range(n):
            coef = (1.0 - s) * coef[:-1] + s * coef[1:]
            rows.append(coef)
        if left:
            return numpy.stack([r[0] for r in rows])
        return numpy.stack([r[-1] for r in rows[::-1]])

    left = split(b, d, True)  # rows: new coefficients as combinations of the old
    piece = split(left, c / d, False) if c > 0.0 else left
    return piece.T


def _tables(n):
    """The first pieces' map (n + 1, (n + 1) INTERVALS) (columns coefficient-major), the
    children's map (SPLIT (n + 1), n + 1) acting on a column of coefficients, and
    reach[m, piece] = max |x|^m over the first pieces."""
    starts = numpy.linspace(-1.0, 1.0, INTERVALS + 1)
    first = numpy.stack(
        [_power_to_bernstein(n, starts[i], starts[i + 1]) for i in range(INTERVALS)], -1
    ).reshape(n + 1, -1)
    edges = numpy.linspace(0.0, 1.0, SPLIT + 1)
    child = numpy.concatenate(
        [_de_casteljau_split(n, edges[i], edges[i + 1]).T for i in range(SPLIT)], 0
    )
    r = numpy.maximum(numpy.abs(starts[:-1]), numpy.abs(starts[1:]))
    return first, child, r[None, :] ** numpy.arange(n + 1)[:, None]


_TABLES = {}


def _sign_changes(b, tol):
    """(V, raw) (K,) of Bernstein coefficients b (n + 1, K) (one piece a column): V the
    sign changes, -1 where a coefficient is within tol (K,) of 0; raw the sign changes
    as rounded. Most pieces have one sign throughout (V = 0): the min and max tell, and
    only the others are counted."""
    v = numpy.where((b.min(0) > tol) | (b.max(0) < -tol), 0, -1)
    raw = numpy.zeros_like(v)
    rest = numpy.flatnonzero(v)
    if rest.size:
        r = b[:, rest]
        pos = r > 0.0
        raw[rest] = (pos[1:] != pos[:-1]).sum(0)
        v[rest] = numpy.where((numpy.abs(r) <= tol[rest]).any(0), -1, raw[rest])
    return v, raw


def unit_real_roots(a):
    """Real roots in [-1, 1] of polynomials a (K, n + 1), lowest power first.

    Returns (row (R,), x (R,), cluster (R,) bool), rows ascending: x a root (Newton
    converged inside its bracket) or, cluster, a start where the pieces could not tell
    (_cluster_starts, _touches).
    """
    k, n1 = a.shape
    n = n1 - 1
    if n not in _TABLES:
        _TABLES[n] = _tables(n)
    first, child, reach = _TABLES[n]
    # (n + 1, INTERVALS, k): the coefficient first, so that min and max run across rows.
    b = (first.T @ a.T).reshape(n1, INTERVALS, k)
    # |M_mk| <= max(|lo|, |hi|)^m on a piece (the blossom of x^m there is a product of
    # m numbers from the piece): the matrix product's rounding is below sum |a_m| r^m.
    tol = SIGN_TOL * (reach.T @ numpy.abs(a).T)  # (INTERVALS, k)
    # Most pieces have one sign throughout (V = 0, no root): only the others go on.
    go = ~((b.min(0) > tol) | (b.max(0) < -tol))
    row, piece = numpy.nonzero(go.T)  # rows ascending, then the pieces in order
    b = b[:, piece, row]  # (n + 1, K): one piece a column
    tol = tol[piece, row]
    lo = numpy.linspace(-1.0, 1.0, INTERVALS + 1)[piece]
    width = 2.0 / INTERVALS
    found = []  # (row, lo, width, tol, P(lo), P(hi)) of the pieces with one root
    touch = []
    parent_e = numpy.zeros(0, dtype=int)  # the roots each split piece was expected to hold
    for level in range(LEVELS + 1):
        v, raw = _sign_changes(b, tol)
        # The roots a piece is expected to hold: V, or where V is unsure the raw count
        # and what its parent expected beyond its sure siblings' V.
        expect = numpy.where(v >= 0, v, numpy.maximum(raw, 1))
        if level:
            kids = v.reshape(-1, SPLIT)
            rest = parent_e - numpy.maximum(kids, 0).sum(-1)
            expect = numpy.where(v >= 0, v, numpy.maximum(expect, numpy.repeat(rest, SPLIT)))
            touch.append(_touches(parent_e, kids, b, row, lo, width))
        one = v == 1
        w = numpy.full(one.sum(), width)
        found.append((row[one], lo[one], w, tol[one], b[0, one], b[-1, one]))
        more = (v >= 2) | (v < 0)
        if level == LEVELS:
            break
        parent_e = expect[more]
        row, lo, tol = row[more], lo[more], numpy.repeat(tol[more], SPLIT)
        # children (SPLIT, n + 1, K) -> (n + 1, K SPLIT), a parent's children adjacent
        b = (child @ b[:, more]).reshape(SPLIT, n1, -1).transpose(1, 2, 0).reshape(n1, -1)
        width /= SPLIT
        row = numpy.repeat(row, SPLIT)
        lo = (lo[:, None] + width * numpy.arange(SPLIT)).ravel()
    c_row, c_x, s_row, s_x = _cluster_starts(row[more], lo[more], width, b[0, more], b[-1, more])
    r_row, r_lo, r_w, r_tol, f_lo, f_hi = (numpy.concatenate(f) for f in zip(*found, strict=True))
    x = bracketed_newton(a[r_row], r_lo, r_lo + r_w, f_lo, f_hi, r_tol)
    rows = numpy.concatenate([r_row, s_row, c_row, *(t[0] for t in touch)])
    xs = numpy.concatenate([x, s_x, c_x, *(t[1] for t in touch)])
    cluster = numpy.arange(rows.size) >= r_row.size + s_row.size
    order = numpy.argsort(rows, kind="stable")
    return rows[order], xs[order], cluster[order]


def _touches(parent_e, kids, b, row, lo, width):
    """Starts (row, x) where a pair of roots counted in a piece left its children.

    A complex pair near the axis is counted by Descartes' rule in pieces wider than
    about its distance from it, then not: a near-double real root that rounding
    turned complex (two modes sharing nearly one theta_22), as the eigenvalue path's
    near-real pairs. parent_e: the roots each parent was expected to hold (its V, or
    for a piece with a coefficient at rounding level, what its raw count and its own
    parent left for it); kids (K, SPLIT) its children's V. The start: the middle of
    the child where P is smallest.
    """
    unsure = (kids < 0).any(-1)
    lost = ~unsure & (kids.sum(-1) < parent_e)
    if not lost.any():
        return row[:0], lo[:0]
    small = numpy.abs(b).min(0).reshape(-1, SPLIT)[lost].argmin(-1)
    pick = numpy.flatnonzero(lost) * SPLIT + small
    return row[pick], lo[pick] + 0.5 * width


def _cluster_starts(row, lo, width, p_lo, p_hi):
    """Starts for runs of adjacent unresolved pieces: (row, x) of each run's ends and
    middle, and (row, x) of each of its pieces where P changes sign (p_lo, p_hi: P at
    the piece's ends).

    The pieces come in (row, lo) order. A run is where P is within its rounding of zero
    (two or three close roots, as where the three legs are alike) or its roots lie
    closer than the last width; its roots are within half the run's width of the middle.
    Four roots can share a run 0.015 wide (a per-leg geometry at low q_z): three starts
    then found three of them. Where P is that small its values still carry the roots'
    signs (measured: the sign changes lay within 5e-4 of the four roots), so each sign
    change is a start too, at the secant's root in its piece: a root's start, as a V = 1
    piece's (the caller keeps its one pair of least |D_13|), not a cluster start.
    """
    if row.size == 0:
        return row, lo, row, lo
    cont = (row[1:] == row[:-1]) & (numpy.abs(lo[1:] - lo[:-1] - width) < 0.5 * width)
    first = numpy.flatnonzero(numpy.r_[True, ~cont])
    last = numpy.r_[first[1:] - 1, row.size - 1]
    a, b = lo[first], lo[last] + width
    x = numpy.stack([a, 0.5 * (a + b), b], -1).ravel()
    flip = p_lo * p_hi < 0.0
    with numpy.errstate(divide="ignore", invalid="ignore"):
        t = numpy.clip(p_lo[flip] / (p_lo[flip] - p_hi[flip]), 0.0, 1.0)
    return numpy.repeat(row[first], 3), x, row[flip], lo[flip] + width * t


def _horner2(a, x):
    """P(x) and P'(x) for a (K, n + 1) lowest power first, x (K,)."""
    p = a[:, -1].copy()
    dp = numpy.zeros_like(x)
    for i in range(a.shape[1] - 2, -1, -1):
        dp = dp * x + p
        p = p * x + a[:, i]
    return p, dp


def bracketed_newton(a, lo, hi, flo, fhi, tol):
    """The root in [lo, hi] of each a (K, n + 1) with one sign change there.

    flo, fhi (K,): P(lo), P(hi). Newton from the secant's root; a step leaving the
    (shrinking) bracket bisects instead.
    A root stops when |P| is within tol (K,), P's rounding there, or its step or
    bracket is below 4 ulps of 1 (|x| <= 1): closer, rounding decides the sign.
    """
    x = lo + (hi - lo) * numpy.clip(flo / (flo - fhi), 0.05, 0.95)
    out = x.copy()
    idx = numpy.arange(x.size)
    lo, hi = lo.copy(), hi.copy()
    for _ in range(NEWTON_STEPS):
        if idx.size == 0:
            break
        f, df = _horner2(a[idx], x)
        same = (f > 0.0) == (flo[idx] > 0.0)
        lo = numpy.where(same, x, lo)
        hi = numpy.where(same, hi, x)
        with numpy.errstate(divide="ignore", invalid="ignore"):
            nx = x - f / df
        bad = ~((nx >= lo) & (nx <= hi))  # also NaN
        nx = numpy.where(bad, 0.5 * (lo + hi), nx)
        small = numpy.abs(f) <= tol[idx]  # x is the root to rounding: keep it
        nx = numpy.where(small, x, nx)
        done = small | (numpy.abs(nx - x) <= 1e-15) | (hi - lo <= 1e-15)
        out[idx] = nx
        keep = ~done
        idx, x, lo, hi = idx[keep], nx[keep], lo[keep], hi[keep]
    return out
