/* All real roots of a polynomial of degree <= KG_RR_DEGREE by the derivative cascade
 * (the roots of p^(k+1) bracket those of p^(k)) with bracketed Newton:
 * KG_RR(real_roots_cascade), the root finder of the bottom FK (degree POLY_DEGREE) and
 * of the double build's top FK (degree 16, roots in [-1, 1] only). The NumPy backend
 * takes companion-matrix eigenvalues instead (plain/roots.py).
 *   1. Validate (NaN/Inf -> KG_ERR_BAD_INPUT), scale by max|c_i| and trim leading
 *      coefficients with |c_i| <= KG_RR_LEAD_TOL * max|c_i| (relative). A polynomial
 *      that is zero or constant after trimming -> KG_ERR_BAD_INPUT.
 *   2. Scale the variable exactly (t = 2^k u) so that every root lies in |u| <= 1.
 *   3. Derivative cascade with bracketed Newton (see KG_RR(real_roots_cascade)).
 *
 * Inlined by the renderer once per instance (so the generated C stays a self-contained
 * drop-in). Before each, the including file defines
 *   KG_RR(name)       the prefix of every symbol of this instance;
 *   KG_RR_DEGREE      the maximum degree N, an integer literal in 1..16;
 *   KG_RR_UNIT        optional, 1: only the roots in [-1, 1] (no trimming of small
 *                     leading coefficients, no scaling of the variable), for a
 *                     polynomial known well on the unit circle, whose large roots are
 *                     those of its reverse; 0 (default): all real roots;
 *   KG_RR_TOUCH_TOL   optional: the relative imaginary part up to which a near-double
 *                     root is still reported (default KG_RR_IMAG_TOL);
 *   KG_RR_WIDTHS      optional, 1: real_roots_cascade takes a fifth argument, the
 *                     half-width of each reported root's cluster (0 for a root bracketed
 *                     by a sign change; for a touch point c, sqrt(2 |p(c) / p''(c)|), where
 *                     the quadratic model's pair of roots, real or complex, lies), so
 *                     that the caller can start on both sides of a near-double root;
 * these five are #undef'd at the end, ready for the next instance. Once, before the
 * first: kg_real, KG_C, KG_FABS, KG_SQRT, <math.h>, the status codes KG_OK,
 * KG_ERR_BAD_INPUT, KG_ERR_NO_CONVERGENCE and optionally KG_RR_LEAD_TOL (each falls
 * back below, for a standalone build). C99, no heap, no static mutable state, no
 * recursion; every array is sized by N (the derivatives are formed one at a time, so
 * the stack grows linearly in N).
 */
#ifndef KG_RR_UNIT
#define KG_RR_UNIT 0
#endif
#ifndef KG_RR_WIDTHS
#define KG_RR_WIDTHS 0
#endif
#ifndef KG_RR_WIDTH_NOISE
#define KG_RR_WIDTH_NOISE KG_C(1e-13)
#endif

#include <float.h>
#if KG_RR_DEGREE < 1 || KG_RR_DEGREE > 16
#error "kinegen roots.c: KG_RR_DEGREE must be in 1..16"
#endif
#ifndef KG_REAL_DEFINED
#define KG_REAL_DEFINED
#ifdef KG_USE_FLOAT
typedef float kg_real;
#else
typedef double kg_real;
#endif
#endif

#ifndef KG_C
#ifdef KG_USE_FLOAT
#define KG_C(x) x##f
#else
#define KG_C(x) x
#endif
#endif

#ifndef KG_OK
#define KG_OK 0
#endif
#ifndef KG_ERR_BAD_INPUT
#define KG_ERR_BAD_INPUT 1
#endif
#ifndef KG_ERR_NO_CONVERGENCE
#define KG_ERR_NO_CONVERGENCE 2
#endif

#ifndef KG_RR_CONSTANTS_DEFINED
#define KG_RR_CONSTANTS_DEFINED
#ifdef KG_USE_FLOAT
#define KG_RR_MAX FLT_MAX
#ifndef KG_RR_LEAD_TOL
#define KG_RR_LEAD_TOL KG_C(1e-6)
#endif
#else
#define KG_RR_MAX DBL_MAX
#ifndef KG_RR_LEAD_TOL
#define KG_RR_LEAD_TOL KG_C(1e-12)
#endif
#endif
#endif /* KG_RR_CONSTANTS_DEFINED */

/* Polynomials below are stored lowest power first: a[0] + a[1] t + ... + a[d] t^d. */

/* Horner evaluation of a (degree d) at x. */
static kg_real KG_RR(rr_eval)(const kg_real *a, int d, kg_real x)
{
    kg_real f = a[d];
    int i;
    for (i = d - 1; i >= 0; --i) {
        f = f * x + a[i];
    }
    return f;
}

/* Horner evaluation of a and a' at x. */
static void KG_RR(rr_eval2)(const kg_real *a, int d, kg_real x, kg_real *f, kg_real *df)
{
    kg_real p = a[d];
    kg_real dp = KG_C(0.0);
    int i;
    for (i = d - 1; i >= 0; --i) {
        dp = dp * x + p;
        p = p * x + a[i];
    }
    *f = p;
    *df = dp;
}

/* Largest |a_i|, i = 0..d. */
static kg_real KG_RR(rr_maxabs)(const kg_real *a, int d)
{
    kg_real m = KG_C(0.0);
    int i;
    for (i = 0; i <= d; ++i) {
        kg_real v = KG_FABS(a[i]);
        if (v > m) {
            m = v;
        }
    }
    return m;
}

/* Scale a so that max|a_i| = 1 (no-op for the zero polynomial). */
static void KG_RR(rr_normalize)(kg_real *a, int d)
{
    kg_real m = KG_RR(rr_maxabs)(a, d);
    int i;
    if (m > KG_C(0.0)) {
        kg_real inv = KG_C(1.0) / m;
        for (i = 0; i <= d; ++i) {
            a[i] *= inv;
        }
    }
}

/* Validate, scale and trim coeffs (highest power first) into p (low power first, degree
 * *d >= 1) in the variable u = t / *tscale, with every root |u| <= 1 and max|p_i| = 1.
 * Returns KG_OK or KG_ERR_BAD_INPUT (NaN/Inf, zero or constant polynomial). */
static int KG_RR(rr_prepare)(const kg_real coeffs[KG_RR_DEGREE + 1], kg_real p[KG_RR_DEGREE + 1], int *d,
                              kg_real *tscale)
{
    kg_real amax = KG_C(0.0);
    int i;
    *tscale = KG_C(1.0);
    for (i = 0; i <= KG_RR_DEGREE; ++i) {
        kg_real v = KG_FABS(coeffs[i]);
        if (!(v <= KG_RR_MAX)) {
            return KG_ERR_BAD_INPUT; /* NaN or Inf */
        }
        if (v > amax) {
            amax = v;
        }
    }
    if (!(amax > KG_C(0.0))) {
        return KG_ERR_BAD_INPUT; /* zero polynomial */
    }
    for (i = 0; i <= KG_RR_DEGREE; ++i) {
        p[i] = coeffs[KG_RR_DEGREE - i] / amax;
    }
    *d = KG_RR_DEGREE;
#if KG_RR_UNIT
    /* Roots in [-1, 1] only: a small leading coefficient stands (it moves no root
     * there), only exact zeros are trimmed, and the variable keeps its scale. */
    while (*d > 0 && p[*d] == KG_C(0.0)) {
        --*d;
    }
    if (*d == 0) {
        return KG_ERR_BAD_INPUT; /* constant polynomial */
    }
    return KG_OK;
#else
    while (*d > 0 && KG_FABS(p[*d]) <= KG_RR_LEAD_TOL) {
        --*d;
    }
    if (*d == 0) {
        return KG_ERR_BAD_INPUT; /* constant polynomial */
    }
    /* Substitute t = S u with S = 2^k >= a Fujiwara-type root bound
     * (|z| <= 2 max_i |p_{d-i}/p_d|^(1/i)), found by doubling/halving so the
     * scaling is exact.  All roots then satisfy |u| <= 1 without being squeezed
     * together, which keeps the cascade's brackets well scaled (it matters
     * in float).  p_i <- p_i S^(i-d): no overflow; terms that underflow are
     * negligible against the leading one. */
    {
        int it, grow = 0;
        for (it = 0; it < 160; ++it) {
            kg_real c = KG_FABS(p[*d]);
            int ok = 1;
            for (i = *d - 1; i >= 0; --i) {
                c *= (*tscale);
                if (KG_FABS(p[i]) > c) {
                    ok = 0;
                }
            }
            if (ok && (grow || !((*tscale) > KG_C(1e-15)))) {
                break; /* smallest power of two that satisfies the bound */
            }
            if (!ok) {
                grow = 1;
                (*tscale) *= KG_C(2.0);
            } else {
                (*tscale) *= KG_C(0.5);
            }
        }
        (*tscale) *= KG_C(2.0);
    }
    {
        kg_real f = KG_C(1.0) / (*tscale), sc = KG_C(1.0);
        for (i = *d; i >= 0; --i) {
            p[i] *= sc;
            sc *= f;
        }
    }
    KG_RR(rr_normalize)(p, *d);
    return KG_OK;
#endif
}

#ifndef KG_RR_IMAG_TOL
#ifdef KG_USE_FLOAT
#define KG_RR_IMAG_TOL KG_C(1e-3)
#define KG_RR_STEP_TOL KG_C(1e-6)
#define KG_RR_SPLIT_TOL KG_C(1e-4)
#else
#define KG_RR_IMAG_TOL KG_C(1e-6)
#define KG_RR_STEP_TOL KG_C(1e-13)
#define KG_RR_SPLIT_TOL KG_C(1e-8)
#endif
#endif
#ifndef KG_RR_TOUCH_TOL
#define KG_RR_TOUCH_TOL KG_RR_IMAG_TOL
#endif

/* Newton inside a bracket [lo, hi] with a(lo) = flo, a(hi) = fhi of opposite signs,
 * started by regula falsi; a step leaving the bracket is replaced by bisection. Stops
 * when a step is below tol (|u| <= 1 here, so absolute): quadratic convergence puts
 * the root at rounding level one step later. Roots of derivatives only split the
 * interval, so they get the looser KG_RR_SPLIT_TOL (an error there matters only for a
 * root of p that close to a critical point: a near-double root, caught by the touch
 * test); the roots of p get KG_RR_STEP_TOL. Returns 0, or 1 after 64 iterations (*x is then the best point). */
static int KG_RR(rr_bracket_newton)(const kg_real *a, int d, kg_real lo, kg_real hi,
                                     kg_real flo, kg_real fhi, kg_real tol, kg_real *x)
{
    kg_real xc;
    const int neg_lo = flo < KG_C(0.0);
    int it;
    /* Start: one end is usually a critical point c (a' = 0) with a small |a(c)|, where
     * a Newton step would shoot off; a's quadratic model there, a(c) + a''(c) h^2 / 2,
     * puts the root at |h| = sqrt(2 |a(c)| / |a''(c)|). Else regula falsi. */
    {
        const int at_lo = KG_FABS(flo) < KG_FABS(fhi);
        const kg_real c = at_lo ? lo : hi, fc = at_lo ? flo : fhi;
        kg_real f2 = KG_C(0.0);
        int i;
        for (i = d; i >= 2; --i) {
            f2 = f2 * c + (kg_real)(i * (i - 1)) * a[i];
        }
        xc = f2 != KG_C(0.0) ? KG_SQRT(KG_FABS(KG_C(2.0) * fc / f2)) : KG_C(0.0);
        xc = at_lo ? lo + xc : hi - xc;
        if (!(xc > lo && xc < hi)) {
            xc = lo - flo * (hi - lo) / (fhi - flo);
        }
    }
    if (!(xc > lo && xc < hi)) {
        xc = KG_C(0.5) * (lo + hi);
    }
    for (it = 0; it < 64; ++it) {
        kg_real f, df, xn;
        KG_RR(rr_eval2)(a, d, xc, &f, &df);
        if (f == KG_C(0.0)) {
            break;
        }
        if ((f < KG_C(0.0)) == neg_lo) {
            lo = xc;
        } else {
            hi = xc;
        }
        xn = xc - f / df;
        if (KG_FABS(xn - xc) <= tol) {
            *x = (xn > lo && xn < hi) ? xn : xc; /* converged (xn may sit on the bracket) */
            return 0;
        }
        if (!(xn > lo && xn < hi)) {
            xn = KG_C(0.5) * (lo + hi); /* also catches df = 0 and NaN */
        }
        if (!(hi - lo > tol)) {
            *x = xn;
            return 0;
        }
        xc = xn;
    }
    *x = xc;
    return it < 64 ? 0 : 1;
}

/* out = the k-th derivative of p (degree d), degree d - k, scaled to max|out_i| = 1
 * (a positive scaling keeps the roots): out_i = p_{i+k} (i+k)! / i!, the factorial
 * ratio built up factor by factor. */
static void KG_RR(rr_derivative)(const kg_real *p, int d, int k, kg_real *out)
{
    kg_real f = KG_C(1.0);
    int i;
    for (i = 2; i <= k; ++i) {
        f *= (kg_real)i; /* k! / 0! */
    }
    for (i = 0; i <= d - k; ++i) {
        out[i] = p[i + k] * f;
        f = f * (kg_real)(i + 1 + k) / (kg_real)(i + 1);
    }
    KG_RR(rr_normalize)(out, d - k);
}

/* All real roots by the roots of the derivatives (the method of C. Yuksel, "High-
 * Performance Polynomial Root Finding for Graphics", HPG 2022; an independent C99
 * version). Returns the distinct real roots ascending in roots[0..*n_roots-1] and KG_OK,
 * KG_ERR_BAD_INPUT (NULL pointer, NaN/Inf coefficient, zero or constant polynomial;
 * *n_roots = 0) or KG_ERR_NO_CONVERGENCE (a bracket ran out of iterations; the best
 * estimates are still returned). Near-double roots:
 *   After KG_RR(rr_prepare) every root lies in |u| <= 1. The (d-1)-th derivative is
 *   linear; going down one derivative at a time, the roots of p^(k+1) split [-1, 1]
 *   into pieces where p^(k) is monotonic, so a sign change brackets exactly one root,
 *   refined by bracketed Newton (KG_RR(rr_bracket_newton)). No chain of remainders, so
 *   the count stays right in float.
 *   A critical point c of p where p nearly touches zero is also reported, once: when a
 *   complex pair x +- iy with |y| <= KG_RR_IMAG_TOL (1 + |t|) would sit there
 *   (|p(c)| <= |p''(c)| y^2 / 2), as numpy.roots followed by an imaginary-part test
 *   would keep it. Callers that need exact roots check them (the kinematics polishes
 *   and tests each one on the loop closures). */
static int KG_RR(real_roots_cascade)(const kg_real coeffs[KG_RR_DEGREE + 1], kg_real roots[KG_RR_DEGREE],
                                      int *n_roots
#if KG_RR_WIDTHS
                                      , kg_real widths[KG_RR_DEGREE]
#endif
                                      )
{
    kg_real p[KG_RR_DEGREE + 1];   /* p itself, degree d */
    kg_real der[KG_RR_DEGREE + 1]; /* the derivative being worked on, degree d - k */
    kg_real pts[KG_RR_DEGREE + 2]; /* -1, roots of the next derivative in (-1, 1), +1 */
    kg_real found[KG_RR_DEGREE + 1];
    kg_real wid[KG_RR_DEGREE + 1]; /* level 0: each found root's cluster half-width */
    kg_real tscale = KG_C(1.0), fnext;
    int d, k, i, j, np, nf, status;
    if (n_roots == 0 || coeffs == 0 || roots == 0) {
        return KG_ERR_BAD_INPUT;
    }
    *n_roots = 0;
    status = KG_RR(rr_prepare)(coeffs, p, &d, &tscale);
    if (status != KG_OK) {
        return status;
    }
    /* der[d - 1] is linear: its root starts the cascade. For d >= 3 the quadratic
     * der[d - 2] is solved in closed form instead (its roots only split the next
     * level's interval, so the formula's rounding is far inside KG_RR_SPLIT_TOL);
     * this saves two bracketed Newton runs. */
    nf = 0;
    if (d >= 3) {
        const kg_real *a = der;
        KG_RR(rr_derivative)(p, d, d - 2, der);
        const kg_real disc = a[1] * a[1] - KG_C(4.0) * a[2] * a[0];
        if (disc > KG_C(0.0)) {
            /* The cancellation-free pair: q = -(a1 + sign(a1) sqrt(disc)) / 2. */
            const kg_real sq = KG_SQRT(disc);
            const kg_real qq = KG_C(-0.5) * (a[1] + (a[1] < KG_C(0.0) ? -sq : sq));
            kg_real x1 = qq / a[2], x2 = qq != KG_C(0.0) ? a[0] / qq : x1;
            if (x1 > x2) {
                const kg_real tmp = x1;
                x1 = x2;
                x2 = tmp;
            }
            if (x1 > KG_C(-1.0) && x1 < KG_C(1.0)) {
                found[nf++] = x1;
            }
            if (x2 > KG_C(-1.0) && x2 < KG_C(1.0) && x2 > x1) {
                found[nf++] = x2;
            }
        }
    } else if (d >= 1) {
        const kg_real *a = der;
        KG_RR(rr_derivative)(p, d, d - 1, der);
        const kg_real x = -a[0] / a[1];
        if (x > KG_C(-1.0) && x < KG_C(1.0)) {
            found[nf++] = x;
        }
    }
    for (k = d >= 3 ? d - 3 : d - 2; k >= 0; --k) {
        const kg_real *a = der;
        const int dk = d - k;
        KG_RR(rr_derivative)(p, d, k, der);
        np = 0;
        pts[np++] = KG_C(-1.0);
        for (i = 0; i < nf; ++i) {
            pts[np++] = found[i];
        }
        pts[np++] = KG_C(1.0);
        nf = 0;
        fnext = KG_RR(rr_eval)(a, dk, pts[0]);
        for (j = 0; j + 1 < np; ++j) {
            const kg_real lo = pts[j], hi = pts[j + 1];
            const kg_real flo = fnext, fhi = KG_RR(rr_eval)(a, dk, hi);
            kg_real x;
            fnext = fhi; /* the next piece's lower end */
            if (flo == KG_C(0.0)) {
                if (nf == 0 || found[nf - 1] < lo) {
                    wid[nf] = KG_C(0.0);
                    found[nf++] = lo; /* an exact root on a split point */
                }
                continue;
            }
            if ((flo < KG_C(0.0)) == (fhi < KG_C(0.0)) || fhi == KG_C(0.0)) {
                continue; /* no sign change: no root inside (an exact one at hi is next) */
            }
            const kg_real tol = k == 0 ? KG_RR_STEP_TOL : KG_RR_SPLIT_TOL;
            if (KG_RR(rr_bracket_newton)(a, dk, lo, hi, flo, fhi, tol, &x) != 0) {
                status = KG_ERR_NO_CONVERGENCE;
            }
            wid[nf] = KG_C(0.0);
            found[nf++] = x;
        }
        if (k == 0) {
            /* Near-double roots: critical points (pts[1..np-2]) where p nearly touches 0. */
            for (j = 1; j + 1 < np; ++j) {
                const kg_real c = pts[j];
                const kg_real y = (KG_RR_TOUCH_TOL) * (KG_C(1.0) + KG_FABS(c) * tscale) / tscale;
                const kg_real y_dup = KG_RR_IMAG_TOL * (KG_C(1.0) + KG_FABS(c) * tscale) / tscale;
                const kg_real f = KG_RR(rr_eval)(a, dk, c);
                kg_real f2 = KG_C(0.0); /* p''(c) of p itself (der[2] is rescaled) */
                int dup = 0;
                for (i = dk; i >= 2; --i) {
                    f2 = f2 * c + (kg_real)(i * (i - 1)) * a[i];
                }
                /* A root already found at the point itself (within the default
                 * tolerance, however wide touch_tol is) makes it no extra candidate. */
                for (i = 0; i < nf; ++i) {
                    dup = dup || KG_FABS(found[i] - c) <= y_dup;
                }
                if (!dup && nf < KG_RR_DEGREE && KG_FABS(f) <= KG_C(0.5) * KG_FABS(f2) * y * y) {
                    /* sides only where p(c) is at its rounding level: elsewhere the sign
                     * of p(c) is right and a real pair would have been bracketed */
                    wid[nf] = f2 != KG_C(0.0) && KG_FABS(f) <= KG_RR_WIDTH_NOISE
                                  ? KG_SQRT(KG_FABS(KG_C(2.0) * f / f2)) * tscale
                                  : KG_C(0.0);
                    found[nf++] = c;
                }
            }
        }
        /* Ascending order for the next level (a touch point may be out of place). */
        for (i = 1; i < nf; ++i) {
            kg_real v = found[i], w = wid[i];
            int m = i - 1;
            while (m >= 0 && found[m] > v) {
                found[m + 1] = found[m];
                wid[m + 1] = wid[m];
                --m;
            }
            found[m + 1] = v;
            wid[m + 1] = w;
        }
    }
    if (d >= 2 && KG_RR(rr_eval)(p, d, KG_C(1.0)) == KG_C(0.0) && nf < KG_RR_DEGREE &&
        (nf == 0 || found[nf - 1] < KG_C(1.0))) {
        wid[nf] = KG_C(0.0);
        found[nf++] = KG_C(1.0); /* an exact root on the bound itself */
    }
    for (i = 0; i < nf; ++i) {
        roots[i] = found[i] * tscale;
#if KG_RR_WIDTHS
        widths[i] = wid[i];
#endif
    }
    *n_roots = nf;
    return status;
}

#undef KG_RR
#undef KG_RR_DEGREE
#undef KG_RR_UNIT
#undef KG_RR_TOUCH_TOL
#undef KG_RR_WIDTHS
