/* Global forward kinematics of the top 3-RRS module: the numerics around the kernels,
 * the C twin of plain/top_global.py.
 *
 * The derivation (derivation/top.py) gives, per theta_i1, the biquadratics
 * W_i W_j D_ij = sum E_ij[a][b] x_i^a x_j^b in x_i = tan((theta_i2 - OFFSET) / 2), the
 * resultant R(x2, x3) = Res_x1(D_12, D_13) as a 5x5 coefficient array, and the bilinear
 * pair forms D_ij = v_i^T M_ij v_j, v = (1, cos, sin). What is left here is plain
 * numerics, in two forms:
 *
 * - double (as NumPy): the second resultant P(x2) = Res_x3(R, D_23) of degree 16 from
 *   its values at the 17th roots of unity (complex 6x6 Sylvester determinants, one
 *   DFT), whose real roots the caller finds with the derivative cascade;
 * - float: where the modes crowd together (several theta_22 within 0.01 rad, common
 *   in the workspace) |P| there is 1e-10 of its size on the unit circle, below float's
 *   rounding in any global representation of P, and its roots are lost. The float
 *   build scans theta_22 instead: on a 96-point grid, each of the four back-
 *   substituted branches (theta_12, theta_32 from the bilinear forms D_12, D_23)
 *   gives the signed D_13, evaluated directly from the geometry (rounding relative to
 *   its own terms). Its sign changes, the vertices of its local minima (near-double
 *   roots) and the folds where a branch ends (D_12 or D_23 tangent) are the starts.
 *
 * Both end in back_substitute: the caller polishes every start on the loop closures
 * and the residual decides. Inlined by the renderer into the generated C file (so it
 * stays a self-contained drop-in). The including file defines kg_real, KG_C, KG_FABS,
 * KG_SQRT, KG_ATAN2, KG_ACOS, KG_COS, KG_SIN, KG_TOP_TOUCH_TOL (rad, float), <math.h>
 * and KG_TG(name), the prefix of every symbol here. C99, no heap, no static mutable
 * state.
 */

#define KG_TG_MAX_CANDIDATES 32

#ifndef KG_USE_FLOAT
#define KG_TG_POINTS 17 /* degree 16 + 1: the Sylvester determinant has degree <= 16 */
#define KG_TG_HALF 9    /* P has real coefficients: P(conj z) = conj P(z) */

/* (cos, sin)(2 pi k / 17), k = 0..16: the DFT's twiddles. */
static const kg_real KG_TG(unit)[KG_TG_POINTS][2] = {
    {KG_C(1.0), KG_C(0.0)},
    {KG_C(0.93247222940435581), KG_C(0.36124166618715292)},
    {KG_C(0.73900891722065909), KG_C(0.67369564364655721)},
    {KG_C(0.44573835577653831), KG_C(0.89516329135506234)},
    {KG_C(0.092268359463302016), KG_C(0.99573417629503447)},
    {KG_C(-0.27366299007208289), KG_C(0.96182564317281904)},
    {KG_C(-0.60263463637925629), KG_C(0.7980172272802396)},
    {KG_C(-0.85021713572961399), KG_C(0.52643216287735606)},
    {KG_C(-0.98297309968390179), KG_C(0.18374951781657037)},
    {KG_C(-0.98297309968390179), KG_C(-0.18374951781657012)},
    {KG_C(-0.8502171357296141), KG_C(-0.52643216287735584)},
    {KG_C(-0.60263463637925718), KG_C(-0.79801722728023894)},
    {KG_C(-0.27366299007208311), KG_C(-0.96182564317281904)},
    {KG_C(0.092268359463302432), KG_C(-0.99573417629503447)},
    {KG_C(0.4457383557765377), KG_C(-0.89516329135506256)},
    {KG_C(0.73900891722065853), KG_C(-0.67369564364655776)},
    {KG_C(0.93247222940435581), KG_C(-0.36124166618715303)},
};

/* det of a 6x6 complex matrix (re, im row-major; destroyed) by Gaussian elimination
 * with partial pivoting on |re| + |im|. */
static void KG_TG(det6)(kg_real re[36], kg_real im[36], kg_real *det_re, kg_real *det_im)
{
    kg_real dr = KG_C(1.0), di = KG_C(0.0);
    int c, r, k;
    for (c = 0; c < 6; ++c) {
        int piv = c;
        kg_real best = KG_FABS(re[6 * c + c]) + KG_FABS(im[6 * c + c]);
        kg_real pr, pi, inv, ir, ii, t;
        for (r = c + 1; r < 6; ++r) {
            const kg_real m = KG_FABS(re[6 * r + c]) + KG_FABS(im[6 * r + c]);
            if (m > best) {
                best = m;
                piv = r;
            }
        }
        if (!(best > KG_C(0.0))) {
            *det_re = KG_C(0.0);
            *det_im = KG_C(0.0);
            return;
        }
        if (piv != c) {
            for (k = c; k < 6; ++k) {
                t = re[6 * c + k];
                re[6 * c + k] = re[6 * piv + k];
                re[6 * piv + k] = t;
                t = im[6 * c + k];
                im[6 * c + k] = im[6 * piv + k];
                im[6 * piv + k] = t;
            }
            dr = -dr;
            di = -di;
        }
        pr = re[6 * c + c];
        pi = im[6 * c + c];
        t = dr * pr - di * pi;
        di = dr * pi + di * pr;
        dr = t;
        inv = KG_C(1.0) / (pr * pr + pi * pi);
        ir = pr * inv; /* 1 / pivot = conj(pivot) / |pivot|^2 */
        ii = -pi * inv;
        for (r = c + 1; r < 6; ++r) {
            const kg_real ar = re[6 * r + c], ai = im[6 * r + c];
            const kg_real fr = ar * ir - ai * ii, fi = ar * ii + ai * ir;
            for (k = c + 1; k < 6; ++k) {
                const kg_real br = re[6 * c + k], bi = im[6 * c + k];
                re[6 * r + k] -= fr * br - fi * bi;
                im[6 * r + k] -= fr * bi + fi * br;
            }
        }
    }
    *det_re = dr;
    *det_im = di;
}

/* Coefficients (17, highest power first) of Q(u) = (1 - t u)^16 P((u + t) / (1 - t u)),
 * P(x) = Res_y(R(x, y), E(x, y)): P in the variable u = tan((phi - delta) / 2) for
 * x = tan(phi / 2), t = tan(delta / 2). The caller picks delta so that the modes' roots
 * lie near |u| = 1, where the values on the unit circle determine them best.
 *
 * R[5 m + k]: the coefficient of x^m y^k (degree 4 in y); E[3 b + c] of x^b y^c (degree
 * 2 in y). Q has degree <= 16 < 17, so its values at the 17th roots of unity determine
 * it exactly (no aliasing); only the first 9 are evaluated (conjugate symmetry). They
 * are Sylvester determinants of R and E with x^m homogenized to (u + t)^m (1 - t u)^(4-m)
 * (R rows) and ^(2-m) (E rows). Each input is scaled by its largest entry first (the
 * roots do not change). Returns 0 when an input is zero or not finite, else 1. */
static int KG_TG(coefficients)(const kg_real R[25], const kg_real E[9], kg_real t,
                               kg_real coeffs[17])
{
    kg_real vr[KG_TG_HALF], vi[KG_TG_HALF];
    kg_real rmax = KG_C(0.0), emax = KG_C(0.0), rs, es;
    int h, m, k, i;
    for (i = 0; i < 25; ++i) {
        rmax = KG_FABS(R[i]) > rmax ? KG_FABS(R[i]) : rmax;
    }
    for (i = 0; i < 9; ++i) {
        emax = KG_FABS(E[i]) > emax ? KG_FABS(E[i]) : emax;
    }
    if (!(rmax > KG_C(0.0) && isfinite(rmax) && emax > KG_C(0.0) && isfinite(emax))) {
        return 0; /* zero, NaN or Inf */
    }
    rs = KG_C(1.0) / rmax;
    es = KG_C(1.0) / emax;
    for (h = 0; h < KG_TG_HALF; ++h) {
        kg_real sr[36], si[36], rr[5], ri[5], qr[3], qi[3];
        kg_real nr[5], ni[5], dr[5], di[5], wr[5], wi[5], w2r[3], w2i[3];
        const kg_real *z = KG_TG(unit)[h];
        const kg_real ar = z[0] + t, ai = z[1], br = KG_C(1.0) - t * z[0], bi = -t * z[1];
        nr[0] = dr[0] = KG_C(1.0); /* (u + t)^m and (1 - t u)^m at u = z */
        ni[0] = di[0] = KG_C(0.0);
        for (m = 1; m < 5; ++m) {
            nr[m] = nr[m - 1] * ar - ni[m - 1] * ai;
            ni[m] = nr[m - 1] * ai + ni[m - 1] * ar;
            dr[m] = dr[m - 1] * br - di[m - 1] * bi;
            di[m] = dr[m - 1] * bi + di[m - 1] * br;
        }
        for (m = 0; m < 5; ++m) { /* x^m homogenized to degree 4 */
            wr[m] = nr[m] * dr[4 - m] - ni[m] * di[4 - m];
            wi[m] = nr[m] * di[4 - m] + ni[m] * dr[4 - m];
        }
        for (m = 0; m < 3; ++m) { /* and to degree 2 */
            w2r[m] = nr[m] * dr[2 - m] - ni[m] * di[2 - m];
            w2i[m] = nr[m] * di[2 - m] + ni[m] * dr[2 - m];
        }
        for (k = 0; k < 5; ++k) { /* r_k = sum_m R[m][k] x^m */
            rr[k] = KG_C(0.0);
            ri[k] = KG_C(0.0);
            for (m = 0; m < 5; ++m) {
                rr[k] += R[5 * m + k] * rs * wr[m];
                ri[k] += R[5 * m + k] * rs * wi[m];
            }
        }
        for (k = 0; k < 3; ++k) {
            qr[k] = KG_C(0.0);
            qi[k] = KG_C(0.0);
            for (m = 0; m < 3; ++m) {
                qr[k] += E[3 * m + k] * es * w2r[m];
                qi[k] += E[3 * m + k] * es * w2i[m];
            }
        }
        for (i = 0; i < 36; ++i) {
            sr[i] = KG_C(0.0);
            si[i] = KG_C(0.0);
        }
        for (i = 0; i < 2; ++i) { /* deg_y E = 2 shifted rows of R, highest power first */
            for (k = 0; k < 5; ++k) {
                sr[6 * i + i + k] = rr[4 - k];
                si[6 * i + i + k] = ri[4 - k];
            }
        }
        for (i = 0; i < 4; ++i) { /* deg_y R = 4 shifted rows of E */
            for (k = 0; k < 3; ++k) {
                sr[6 * (2 + i) + i + k] = qr[2 - k];
                si[6 * (2 + i) + i + k] = qi[2 - k];
            }
        }
        KG_TG(det6)(sr, si, &vr[h], &vi[h]);
    }
    /* c_m = (v_0 + 2 sum_h Re(v_h conj(z_h)^m)) / 17: the inverse DFT of the 17 values. */
    for (m = 0; m < KG_TG_POINTS; ++m) {
        kg_real c = vr[0];
        for (h = 1; h < KG_TG_HALF; ++h) {
            const kg_real *u = KG_TG(unit)[(h * m) % KG_TG_POINTS];
            c += KG_C(2.0) * (vr[h] * u[0] + vi[h] * u[1]);
        }
        coeffs[KG_TG_POINTS - 1 - m] = c / (kg_real)KG_TG_POINTS;
    }
    return 1;
}
#endif /* !KG_USE_FLOAT */

/* Both angles theta with a cos(theta) + b sin(theta) + c = 0, with their cos and sin:
 * atan2(b, a) -/+ acos(-c / hypot(a, b)), the argument clipped to [-1, 1] (a real root
 * of P makes it so up to rounding; a tangency gives the double angle twice). cos/sin
 * by the angle sum from a / h, b / h and the argument: no sin or cos call. */
static void KG_TG(linear_roots)(kg_real a, kg_real b, kg_real c, kg_real theta[2],
                                kg_real cs[2][2])
{
    const kg_real h = KG_SQRT(a * a + b * b);
    const kg_real base = KG_ATAN2(b, a);
    kg_real arg = h > KG_C(0.0) ? -c / h : KG_C(1.0);
    kg_real half, sh, cb, sb;
    int k;
    if (!(arg >= KG_C(-1.0))) {
        arg = arg < KG_C(-1.0) ? KG_C(-1.0) : KG_C(1.0); /* NaN: 1, as NumPy */
    }
    arg = arg > KG_C(1.0) ? KG_C(1.0) : arg;
    half = KG_ACOS(arg);
    sh = KG_SQRT(KG_C(1.0) - arg * arg);
    cb = h > KG_C(0.0) ? a / h : KG_C(1.0);
    sb = h > KG_C(0.0) ? b / h : KG_C(0.0);
    for (k = 0; k < 2; ++k) {
        const kg_real sgn = k == 0 ? KG_C(-1.0) : KG_C(1.0); /* base - half, base + half */
        theta[k] = base + sgn * half;
        cs[k][0] = cb * arg - sgn * sb * sh;
        cs[k][1] = sb * arg + sgn * cb * sh;
    }
}

/* For theta_22 (cos c2, sin s2): the two theta_32 of D_23 = (v_2^T M_23) v_3 = 0 and
 * the two theta_12 of D_12 = (M_12 v_2) . v_1 = 0, and |D_13| = |v_1^T M_13 v_3| of the
 * four pairs (a, b) at d13[2 a + b] (+inf where not finite). M_ij row-major. For a simple
 * real root of P one pair closes D_13; where two modes share (nearly) one theta_22, two
 * do, so the caller keeps every pair whose |D_13| is small. */
static void KG_TG(back_substitute)(kg_real c2, kg_real s2, const kg_real M12[9],
                                   const kg_real M13[9], const kg_real M23[9],
                                   kg_real th1[2], kg_real cs1[2][2], kg_real th3[2],
                                   kg_real cs3[2][2], kg_real d13[4])
{
    const kg_real v2[3] = {KG_C(1.0), c2, s2};
    kg_real row[3], col[3];
    int i, a, b;
    for (i = 0; i < 3; ++i) {
        row[i] = v2[0] * M23[i] + v2[1] * M23[3 + i] + v2[2] * M23[6 + i];
        col[i] = M12[3 * i] * v2[0] + M12[3 * i + 1] * v2[1] + M12[3 * i + 2] * v2[2];
    }
    KG_TG(linear_roots)(row[1], row[2], row[0], th3, cs3);
    KG_TG(linear_roots)(col[1], col[2], col[0], th1, cs1);
    for (a = 0; a < 2; ++a) {
        const kg_real v1[3] = {KG_C(1.0), cs1[a][0], cs1[a][1]};
        for (b = 0; b < 2; ++b) {
            const kg_real v3[3] = {KG_C(1.0), cs3[b][0], cs3[b][1]};
            kg_real s = KG_C(0.0);
            int j;
            for (i = 0; i < 3; ++i) {
                for (j = 0; j < 3; ++j) {
                    s += v1[i] * M13[3 * i + j] * v3[j];
                }
            }
            s = KG_FABS(s);
            d13[2 * a + b] = isfinite(s) ? s : (kg_real)INFINITY;
        }
    }
}

#ifdef KG_USE_FLOAT
#define KG_TG_SCAN 128 /* theta_22 grid points (spacing 0.049 rad) */
#define KG_TG_SCAN_COS KG_C(0.99879545620517241) /* cos, sin(2 pi / 128) */
#define KG_TG_SCAN_SIN KG_C(0.049067674327418015)
#define KG_TG_FOLD_STEPS 8 /* bisections locating where a branch ends */
#define KG_TG_REFINE_STEPS 6
#define KG_TG_REFINE_TOL KG_C(1e-4) /* rad: a bracket this narrow is start enough */

/* One scan point theta_22 (cos c2, sin s2): the signed D_13 of the four branches
 * (theta_12 branch a, theta_32 branch b) at h[2 a + b]; *ok1, *ok3: whether D_12 = 0
 * and D_23 = 0 have real solutions theta_12, theta_32 there (h only where both). */
static void KG_TG(branches)(kg_real c2, kg_real s2, const kg_real M12[9], const kg_real M13[9],
                            const kg_real M23[9], kg_real h[4], int *ok1, int *ok3)
{
    const kg_real v2[3] = {KG_C(1.0), c2, s2};
    kg_real row[3], col[3], v1[2][3], v3[2][3], lin[2][3];
    int i, a, b, side;
    for (i = 0; i < 3; ++i) {
        row[i] = v2[0] * M23[i] + v2[1] * M23[3 + i] + v2[2] * M23[6 + i];
        col[i] = M12[3 * i] * v2[0] + M12[3 * i + 1] * v2[1] + M12[3 * i + 2] * v2[2];
    }
    lin[0][0] = col[1]; /* a cos + b sin + c = 0 of theta_12 (side 0), theta_32 (side 1) */
    lin[0][1] = col[2];
    lin[0][2] = col[0];
    lin[1][0] = row[1];
    lin[1][1] = row[2];
    lin[1][2] = row[0];
    for (side = 0; side < 2; ++side) {
        const kg_real la = lin[side][0], lb = lin[side][1];
        const kg_real hh = KG_SQRT(la * la + lb * lb);
        const kg_real inv = hh > KG_C(0.0) ? KG_C(1.0) / hh : KG_C(0.0);
        const kg_real arg = -lin[side][2] * inv, cb = la * inv, sb = lb * inv;
        const int ok = hh > KG_C(0.0) && KG_FABS(arg) <= KG_C(1.0);
        const kg_real sh = ok ? KG_SQRT(KG_C(1.0) - arg * arg) : KG_C(0.0);
        kg_real (*v)[3] = side == 0 ? v1 : v3;
        for (a = 0; a < 2; ++a) { /* base - half, base + half (as linear_roots) */
            const kg_real sgn = a == 0 ? KG_C(-1.0) : KG_C(1.0);
            v[a][0] = KG_C(1.0);
            v[a][1] = cb * arg - sgn * sb * sh;
            v[a][2] = sb * arg + sgn * cb * sh;
        }
        if (side == 0) {
            *ok1 = ok;
        } else {
            *ok3 = ok;
        }
    }
    for (a = 0; a < 2; ++a) {
        for (b = 0; b < 2; ++b) {
            kg_real s = KG_C(0.0);
            int j;
            for (i = 0; i < 3; ++i) {
                for (j = 0; j < 3; ++j) {
                    s += v1[a][i] * M13[3 * i + j] * v3[b][j];
                }
            }
            h[2 * a + b] = s;
        }
    }
}

/* Add a start theta_22 = phi (with cos, sin) unless the list is full. */
static void KG_TG(add)(kg_real phi, kg_real c, kg_real s, kg_real out[KG_TG_MAX_CANDIDATES],
                       kg_real cs[KG_TG_MAX_CANDIDATES][2], int *n, int *overflow)
{
    if (*n >= KG_TG_MAX_CANDIDATES) {
        *overflow = 1;
        return;
    }
    out[*n] = phi;
    cs[*n][0] = c;
    cs[*n][1] = s;
    *n += 1;
}

/* Where between lo (both branches real) and hi (one not) a branch ends: bisection. */
static kg_real KG_TG(fold)(kg_real lo, kg_real hi, const kg_real M12[9], const kg_real M13[9],
                           const kg_real M23[9])
{
    int it;
    for (it = 0; it < KG_TG_FOLD_STEPS; ++it) {
        const kg_real mid = KG_C(0.5) * (lo + hi);
        kg_real h[4];
        int ok1, ok3;
        KG_TG(branches)(KG_COS(mid), KG_SIN(mid), M12, M13, M23, h, &ok1, &ok3);
        if (ok1 && ok3) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}

/* A zero of branch k's D_13 between x0 and x1 (values h0, h1 of opposite signs): the
 * Illinois variant of regula falsi, KG_TG_REFINE_STEPS evaluations at most (a start
 * for Newton needs no more; the linear interpolant alone can land nearer a
 * neighbouring mode where two zeros share a grid cell). */
static kg_real KG_TG(refine)(int k, kg_real x0, kg_real x1, kg_real h0, kg_real h1,
                             const kg_real M12[9], const kg_real M13[9], const kg_real M23[9])
{
    kg_real x = x0 + (x1 - x0) * h0 / (h0 - h1);
    int it, side = 0;
    for (it = 0; it < KG_TG_REFINE_STEPS && KG_FABS(x1 - x0) > KG_TG_REFINE_TOL; ++it) {
        kg_real h[4];
        int ok1, ok3;
        KG_TG(branches)(KG_COS(x), KG_SIN(x), M12, M13, M23, h, &ok1, &ok3);
        if (!(ok1 && ok3) || h[k] == KG_C(0.0)) {
            break;
        }
        if ((h[k] < KG_C(0.0)) == (h0 < KG_C(0.0))) {
            x0 = x;
            h0 = h[k];
            if (side == -1) {
                h1 *= KG_C(0.5);
            }
            side = -1;
        } else {
            x1 = x;
            h1 = h[k];
            if (side == 1) {
                h0 *= KG_C(0.5);
            }
            side = 1;
        }
        x = x0 + (x1 - x0) * h0 / (h0 - h1);
    }
    return x;
}

/* Three points of branch k's D_13, the middle one the smallest |value| and all of one
 * sign: where the parabola through them dips to (nearly) zero, two close zeros may
 * hide between (a near-double root, as a complex pair within KG_TOP_TOUCH_TOL rad
 * would be): its vertex is a start, and both its crossings where it crosses. */
static void KG_TG(vertex)(kg_real x0, kg_real a, kg_real x1, kg_real m, kg_real x2, kg_real b,
                          kg_real out[KG_TG_MAX_CANDIDATES], kg_real cs[KG_TG_MAX_CANDIDATES][2],
                          int *n, int *overflow)
{
    const kg_real d0 = (m - a) / (x1 - x0), d1 = (b - m) / (x2 - x1);
    const kg_real c2 = (d1 - d0) / (x2 - x0); /* p(x) = m + d (x - x1) + c2 (x - x1)^2 */
    const kg_real d = d0 + c2 * (x1 - x0);     /* slope at x1 */
    kg_real x, vtx;
    if (!((a < KG_C(0.0)) == (m < KG_C(0.0)) && (m < KG_C(0.0)) == (b < KG_C(0.0)) &&
          KG_FABS(m) <= KG_FABS(a) && KG_FABS(m) <= KG_FABS(b) && c2 != KG_C(0.0))) {
        return;
    }
    x = x1 - KG_C(0.5) * d / c2;
    vtx = m - KG_C(0.25) * d * d / c2;
    if (!(x > x0 && x < x2)) {
        return;
    }
    if ((vtx < KG_C(0.0)) != (m < KG_C(0.0)) ||
        KG_FABS(vtx) <= KG_FABS(c2) * KG_TOP_TOUCH_TOL * KG_TOP_TOUCH_TOL) {
        /* The parabola is rough over a grid cell: the vertex and a point either side
         * (its crossings, or a third of the spacing), for two zeros it may not show. */
        const kg_real w0 = KG_SQRT(KG_FABS(vtx / c2)), w1 = (x2 - x0) / KG_C(6.0);
        const kg_real w = w0 > w1 ? w0 : w1;
        KG_TG(add)(x, KG_COS(x), KG_SIN(x), out, cs, n, overflow);
        KG_TG(add)(x - w, KG_COS(x - w), KG_SIN(x - w), out, cs, n, overflow);
        KG_TG(add)(x + w, KG_COS(x + w), KG_SIN(x + w), out, cs, n, overflow);
    }
}

/* Starts theta_22 for the float build: see the file's comment. Returns the count;
 * *overflow is set when more than KG_TG_MAX_CANDIDATES were found. */
static int KG_TG(scan)(const kg_real M12[9], const kg_real M13[9], const kg_real M23[9],
                       kg_real phi[KG_TG_MAX_CANDIDATES], kg_real cs[KG_TG_MAX_CANDIDATES][2],
                       int *overflow)
{
    const kg_real step = KG_C(6.2831853071795862) / (kg_real)KG_TG_SCAN;
    kg_real h[3][4] = {{KG_C(0.0)}}, c = KG_C(1.0), s = KG_C(0.0); /* h[2]: this point */
    int ok[3] = {0, 0, 0}, j, k, n = 0;
    *overflow = 0;
    for (j = 0; j <= KG_TG_SCAN + 1; ++j) { /* two more: the grid closes the circle */
        const kg_real th = step * (kg_real)j, prev = th - step;
        int ok1, ok3;
        for (k = 0; k < 4; ++k) {
            h[0][k] = h[1][k];
            h[1][k] = h[2][k];
        }
        ok[0] = ok[1];
        ok[1] = ok[2];
        KG_TG(branches)(c, s, M12, M13, M23, h[2], &ok1, &ok3);
        ok[2] = ok1 && ok3;
        {
            const kg_real cn = c * KG_TG_SCAN_COS - s * KG_TG_SCAN_SIN;
            s = s * KG_TG_SCAN_COS + c * KG_TG_SCAN_SIN;
            c = cn;
        }
        if (j == 0) {
            continue;
        }
        if (ok[1] != ok[2] && j <= KG_TG_SCAN) {
            /* A branch ends in between: start at its end, and treat [end, valid point]
             * as a cell (its sign changes are modes close to the fold). */
            const kg_real f = ok[1] ? KG_TG(fold)(prev, th, M12, M13, M23)
                                    : KG_TG(fold)(th, prev, M12, M13, M23);
            const kg_real cf = KG_COS(f), sf = KG_SIN(f), other = ok[1] ? prev : th;
            const kg_real *hv = ok[1] ? h[1] : h[2];
            kg_real hf[4];
            int f1, f3;
            kg_real hi[4], inner;
            int i1 = 0, i3 = 0;
            KG_TG(add)(f, cf, sf, phi, cs, &n, overflow);
            KG_TG(branches)(cf, sf, M12, M13, M23, hf, &f1, &f3);
            for (k = 0; k < 4; ++k) {
                if ((hf[k] < KG_C(0.0)) != (hv[k] < KG_C(0.0))) {
                    const kg_real x = KG_TG(refine)(k, f, other, hf[k], hv[k], M12, M13, M23);
                    KG_TG(add)(x, KG_COS(x), KG_SIN(x), phi, cs, &n, overflow);
                }
            }
            /* The valid point's minimum test with the fold as its outer neighbour: the
             * grid neighbour it lacks. Its inner neighbour: j - 2, or j + 1 (computed). */
            inner = ok[1] ? prev - step : th + step;
            if (ok[1] && ok[0]) {
                for (k = 0; k < 4; ++k) {
                    hi[k] = h[0][k];
                }
                i1 = i3 = 1;
            } else if (ok[2]) {
                KG_TG(branches)(KG_COS(inner), KG_SIN(inner), M12, M13, M23, hi, &i1, &i3);
            }
            for (k = 0; i1 && i3 && k < 4; ++k) {
                if (ok[1]) {
                    KG_TG(vertex)(inner, hi[k], other, hv[k], f, hf[k], phi, cs, &n, overflow);
                } else {
                    KG_TG(vertex)(f, hf[k], other, hv[k], inner, hi[k], phi, cs, &n, overflow);
                }
            }
        }
        if (!(ok[1] && ok[2]) || j > KG_TG_SCAN) {
            continue;
        }
        for (k = 0; k < 4; ++k) { /* sign changes: the zero inside */
            const kg_real a = h[1][k], b = h[2][k];
            if ((a < KG_C(0.0)) != (b < KG_C(0.0))) {
                const kg_real x = KG_TG(refine)(k, prev, th, a, b, M12, M13, M23);
                KG_TG(add)(x, KG_COS(x), KG_SIN(x), phi, cs, &n, overflow);
            }
        }
        if (!ok[0] || j < 2) {
            continue;
        }
        for (k = 0; k < 4; ++k) { /* local minima of |D_13| */
            KG_TG(vertex)(prev - step, h[0][k], prev, h[1][k], th, h[2][k], phi, cs, &n, overflow);
        }
    }
    return n;
}
#endif /* KG_USE_FLOAT */

