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
 *   build scans theta_22 instead: on a 128-point grid, each of the four back-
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
            if (ar == KG_C(0.0) && ai == KG_C(0.0)) {
                continue; /* the Sylvester matrix is banded: most rows need no update */
            }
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
    kg_real rmax = KG_C(0.0), emax = KG_C(0.0), rs, es, Rs[25], Es[9];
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
    for (i = 0; i < 25; ++i) {
        Rs[i] = R[i] * rs;
    }
    for (i = 0; i < 9; ++i) {
        Es[i] = E[i] * es;
    }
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
                rr[k] += Rs[5 * m + k] * wr[m];
                ri[k] += Rs[5 * m + k] * wi[m];
            }
        }
        for (k = 0; k < 3; ++k) {
            qr[k] = KG_C(0.0);
            qi[k] = KG_C(0.0);
            for (m = 0; m < 3; ++m) {
                qr[k] += Es[3 * m + k] * w2r[m];
                qi[k] += Es[3 * m + k] * w2i[m];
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
        int j = 0; /* h m mod 17, stepped (j, m < 17) */
        for (h = 1; h < KG_TG_HALF; ++h) {
            const kg_real *u;
            j += m;
            j = j >= KG_TG_POINTS ? j - KG_TG_POINTS : j;
            u = KG_TG(unit)[j];
            c += KG_C(2.0) * (vr[h] * u[0] + vi[h] * u[1]);
        }
        coeffs[KG_TG_POINTS - 1 - m] = c / (kg_real)KG_TG_POINTS;
    }
    return 1;
}
/* beta[k][i]: the Bernstein coefficients (degree 16, on [-1, 1]) of u^k, all within [-1, 1]
 * (each a signed average of +-1); exact rationals C(k,j) C(16-k,i-j) (-1)^(k-j) / C(16,i)
 * summed over j, rounded once. */
static const kg_real KG_TG(bernstein)[KG_TG_POINTS][KG_TG_POINTS] = {
    {KG_C(1.0), KG_C(1.0), KG_C(1.0), KG_C(1.0), KG_C(1.0), KG_C(1.0), KG_C(1.0), KG_C(1.0),
     KG_C(1.0), KG_C(1.0), KG_C(1.0), KG_C(1.0), KG_C(1.0), KG_C(1.0), KG_C(1.0), KG_C(1.0),
     KG_C(1.0)},
    {KG_C(-1.0), KG_C(-0.875), KG_C(-0.75), KG_C(-0.625), KG_C(-0.5), KG_C(-0.375),
     KG_C(-0.25), KG_C(-0.125), KG_C(0.0), KG_C(0.125), KG_C(0.25), KG_C(0.375), KG_C(0.5),
     KG_C(0.625), KG_C(0.75), KG_C(0.875), KG_C(1.0)},
    {KG_C(1.0), KG_C(0.75), KG_C(0.5333333333333333), KG_C(0.35), KG_C(0.2),
     KG_C(0.08333333333333333), KG_C(0.0), KG_C(-0.05), KG_C(-0.06666666666666667),
     KG_C(-0.05), KG_C(0.0), KG_C(0.08333333333333333), KG_C(0.2), KG_C(0.35),
     KG_C(0.5333333333333333), KG_C(0.75), KG_C(1.0)},
    {KG_C(-1.0), KG_C(-0.625), KG_C(-0.35), KG_C(-0.16071428571428573),
     KG_C(-0.04285714285714286), KG_C(0.017857142857142856), KG_C(0.03571428571428571),
     KG_C(0.025), KG_C(0.0), KG_C(-0.025), KG_C(-0.03571428571428571),
     KG_C(-0.017857142857142856), KG_C(0.04285714285714286), KG_C(0.16071428571428573),
     KG_C(0.35), KG_C(0.625), KG_C(1.0)},
    {KG_C(1.0), KG_C(0.5), KG_C(0.2), KG_C(0.04285714285714286), KG_C(-0.01978021978021978),
     KG_C(-0.027472527472527472), KG_C(-0.01098901098901099), KG_C(0.007692307692307693),
     KG_C(0.015384615384615385), KG_C(0.007692307692307693), KG_C(-0.01098901098901099),
     KG_C(-0.027472527472527472), KG_C(-0.01978021978021978), KG_C(0.04285714285714286),
     KG_C(0.2), KG_C(0.5), KG_C(1.0)},
    {KG_C(-1.0), KG_C(-0.375), KG_C(-0.08333333333333333), KG_C(0.017857142857142856),
     KG_C(0.027472527472527472), KG_C(0.007783882783882784), KG_C(-0.008241758241758242),
     KG_C(-0.009615384615384616), KG_C(0.0), KG_C(0.009615384615384616),
     KG_C(0.008241758241758242), KG_C(-0.007783882783882784), KG_C(-0.027472527472527472),
     KG_C(-0.017857142857142856), KG_C(0.08333333333333333), KG_C(0.375), KG_C(1.0)},
    {KG_C(1.0), KG_C(0.25), KG_C(0.0), KG_C(-0.03571428571428571), KG_C(-0.01098901098901099),
     KG_C(0.008241758241758242), KG_C(0.007992007992007992), KG_C(-0.0017482517482517483),
     KG_C(-0.006993006993006993), KG_C(-0.0017482517482517483), KG_C(0.007992007992007992),
     KG_C(0.008241758241758242), KG_C(-0.01098901098901099), KG_C(-0.03571428571428571),
     KG_C(0.0), KG_C(0.25), KG_C(1.0)},
    {KG_C(-1.0), KG_C(-0.125), KG_C(0.05), KG_C(0.025), KG_C(-0.007692307692307693),
     KG_C(-0.009615384615384616), KG_C(0.0017482517482517483), KG_C(0.006118881118881119),
     KG_C(0.0), KG_C(-0.006118881118881119), KG_C(-0.0017482517482517483),
     KG_C(0.009615384615384616), KG_C(0.007692307692307693), KG_C(-0.025), KG_C(-0.05),
     KG_C(0.125), KG_C(1.0)},
    {KG_C(1.0), KG_C(0.0), KG_C(-0.06666666666666667), KG_C(0.0), KG_C(0.015384615384615385),
     KG_C(0.0), KG_C(-0.006993006993006993), KG_C(0.0), KG_C(0.005439005439005439), KG_C(0.0),
     KG_C(-0.006993006993006993), KG_C(0.0), KG_C(0.015384615384615385), KG_C(0.0),
     KG_C(-0.06666666666666667), KG_C(0.0), KG_C(1.0)},
    {KG_C(-1.0), KG_C(0.125), KG_C(0.05), KG_C(-0.025), KG_C(-0.007692307692307693),
     KG_C(0.009615384615384616), KG_C(0.0017482517482517483), KG_C(-0.006118881118881119),
     KG_C(0.0), KG_C(0.006118881118881119), KG_C(-0.0017482517482517483),
     KG_C(-0.009615384615384616), KG_C(0.007692307692307693), KG_C(0.025), KG_C(-0.05),
     KG_C(-0.125), KG_C(1.0)},
    {KG_C(1.0), KG_C(-0.25), KG_C(0.0), KG_C(0.03571428571428571), KG_C(-0.01098901098901099),
     KG_C(-0.008241758241758242), KG_C(0.007992007992007992), KG_C(0.0017482517482517483),
     KG_C(-0.006993006993006993), KG_C(0.0017482517482517483), KG_C(0.007992007992007992),
     KG_C(-0.008241758241758242), KG_C(-0.01098901098901099), KG_C(0.03571428571428571),
     KG_C(0.0), KG_C(-0.25), KG_C(1.0)},
    {KG_C(-1.0), KG_C(0.375), KG_C(-0.08333333333333333), KG_C(-0.017857142857142856),
     KG_C(0.027472527472527472), KG_C(-0.007783882783882784), KG_C(-0.008241758241758242),
     KG_C(0.009615384615384616), KG_C(0.0), KG_C(-0.009615384615384616),
     KG_C(0.008241758241758242), KG_C(0.007783882783882784), KG_C(-0.027472527472527472),
     KG_C(0.017857142857142856), KG_C(0.08333333333333333), KG_C(-0.375), KG_C(1.0)},
    {KG_C(1.0), KG_C(-0.5), KG_C(0.2), KG_C(-0.04285714285714286), KG_C(-0.01978021978021978),
     KG_C(0.027472527472527472), KG_C(-0.01098901098901099), KG_C(-0.007692307692307693),
     KG_C(0.015384615384615385), KG_C(-0.007692307692307693), KG_C(-0.01098901098901099),
     KG_C(0.027472527472527472), KG_C(-0.01978021978021978), KG_C(-0.04285714285714286),
     KG_C(0.2), KG_C(-0.5), KG_C(1.0)},
    {KG_C(-1.0), KG_C(0.625), KG_C(-0.35), KG_C(0.16071428571428573),
     KG_C(-0.04285714285714286), KG_C(-0.017857142857142856), KG_C(0.03571428571428571),
     KG_C(-0.025), KG_C(0.0), KG_C(0.025), KG_C(-0.03571428571428571),
     KG_C(0.017857142857142856), KG_C(0.04285714285714286), KG_C(-0.16071428571428573),
     KG_C(0.35), KG_C(-0.625), KG_C(1.0)},
    {KG_C(1.0), KG_C(-0.75), KG_C(0.5333333333333333), KG_C(-0.35), KG_C(0.2),
     KG_C(-0.08333333333333333), KG_C(0.0), KG_C(0.05), KG_C(-0.06666666666666667), KG_C(0.05),
     KG_C(0.0), KG_C(-0.08333333333333333), KG_C(0.2), KG_C(-0.35), KG_C(0.5333333333333333),
     KG_C(-0.75), KG_C(1.0)},
    {KG_C(-1.0), KG_C(0.875), KG_C(-0.75), KG_C(0.625), KG_C(-0.5), KG_C(0.375), KG_C(-0.25),
     KG_C(0.125), KG_C(0.0), KG_C(-0.125), KG_C(0.25), KG_C(-0.375), KG_C(0.5), KG_C(-0.625),
     KG_C(0.75), KG_C(-0.875), KG_C(1.0)},
    {KG_C(1.0), KG_C(-1.0), KG_C(1.0), KG_C(-1.0), KG_C(1.0), KG_C(-1.0), KG_C(1.0),
     KG_C(-1.0), KG_C(1.0), KG_C(-1.0), KG_C(1.0), KG_C(-1.0), KG_C(1.0), KG_C(-1.0),
     KG_C(1.0), KG_C(-1.0), KG_C(1.0)},
};

/* Whether P (coeffs, highest power first, degree 16) provably has no real root on
 * [-1, 1]: its Bernstein coefficients there, b_i = sum_k a_k beta[k][i], all exceed
 * tol max|a| in one sign. P is a convex combination of them on [-1, 1], so |P| >= tol
 * max|a| there (b's own rounding is below 17 x 17 eps max|a|), far above P's error (its
 * coefficients ~1e-13 of max|a| off: the determinants' and the DFT's rounding), so the
 * exact resultant has no root there either: no mode has |theta_22| <= pi / 2. */
static int KG_TG(unit_root_free)(const kg_real coeffs[KG_TG_POINTS], kg_real tol)
{
    kg_real amax = KG_C(0.0), lo = (kg_real)INFINITY, hi = -(kg_real)INFINITY;
    int i, k;
    for (k = 0; k < KG_TG_POINTS; ++k) {
        amax = KG_FABS(coeffs[k]) > amax ? KG_FABS(coeffs[k]) : amax;
    }
    for (i = 0; i < KG_TG_POINTS; ++i) {
        kg_real b = KG_C(0.0);
        for (k = 0; k < KG_TG_POINTS; ++k) {
            b += coeffs[KG_TG_POINTS - 1 - k] * KG_TG(bernstein)[k][i];
        }
        lo = b < lo ? b : lo;
        hi = b > hi ? b : hi;
    }
    return lo > tol * amax || hi < -tol * amax; /* false for NaN */
}

#endif /* !KG_USE_FLOAT */

/* cos and sin of both angles theta with a cos(theta) + b sin(theta) + c = 0,
 * atan2(b, a) -/+ acos(-c / hypot(a, b)), the argument clipped to [-1, 1] (a real root
 * of P makes it so up to rounding; a tangency gives the double angle twice): by the
 * angle sum from a / h, b / h and the argument, no trig call (the polish needs the
 * angle itself only for a long step, top_polish). NaN in, NaN out. */
static void KG_TG(linear_roots)(kg_real a, kg_real b, kg_real c, kg_real cs[2][2])
{
    const kg_real h = KG_SQRT(a * a + b * b);
    kg_real arg = h > KG_C(0.0) ? -c / h : KG_C(1.0);
    kg_real sh, cb, sb;
    int k;
    if (!(arg >= KG_C(-1.0))) {
        arg = arg < KG_C(-1.0) ? KG_C(-1.0) : KG_C(1.0); /* NaN: 1, as NumPy */
    }
    arg = arg > KG_C(1.0) ? KG_C(1.0) : arg;
    sh = KG_SQRT(KG_C(1.0) - arg * arg);
    cb = h > KG_C(0.0) ? a / h : KG_C(1.0);
    sb = h > KG_C(0.0) ? b / h : KG_C(0.0);
    for (k = 0; k < 2; ++k) {
        const kg_real sgn = k == 0 ? KG_C(-1.0) : KG_C(1.0); /* base - half, base + half */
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
                                   kg_real cs1[2][2], kg_real cs3[2][2], kg_real d13[4])
{
    const kg_real v2[3] = {KG_C(1.0), c2, s2};
    kg_real row[3], col[3];
    int i, a, b;
    for (i = 0; i < 3; ++i) {
        row[i] = v2[0] * M23[i] + v2[1] * M23[3 + i] + v2[2] * M23[6 + i];
        col[i] = M12[3 * i] * v2[0] + M12[3 * i + 1] * v2[1] + M12[3 * i + 2] * v2[2];
    }
    KG_TG(linear_roots)(row[1], row[2], row[0], cs3);
    KG_TG(linear_roots)(col[1], col[2], col[0], cs1);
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
#define KG_TG_FOLD_STEPS 8 /* bisections locating where a branch ends */
#define KG_TG_REFINE_STEPS 6
#define KG_TG_REFINE_TOL KG_C(1e-4) /* rad: a bracket this narrow is start enough */

/* (cos, sin)(2 pi j / 128), j = 0..127: the scan's grid, exact to the last bit (a rotation
 * recurrence drifts by ~1e-5 over the circle in float, and the starts inherit it). */
static const kg_real KG_TG(grid)[KG_TG_SCAN][2] = {
    {KG_C(1.0), KG_C(0.0)},
    {KG_C(0.9987954562051724), KG_C(0.049067674327418015)},
    {KG_C(0.9951847266721969), KG_C(0.0980171403295606)},
    {KG_C(0.989176509964781), KG_C(0.14673047445536175)},
    {KG_C(0.9807852804032304), KG_C(0.19509032201612825)},
    {KG_C(0.970031253194544), KG_C(0.24298017990326387)},
    {KG_C(0.9569403357322088), KG_C(0.29028467725446233)},
    {KG_C(0.9415440651830208), KG_C(0.33688985339222005)},
    {KG_C(0.9238795325112867), KG_C(0.3826834323650898)},
    {KG_C(0.9039892931234433), KG_C(0.4275550934302821)},
    {KG_C(0.881921264348355), KG_C(0.47139673682599764)},
    {KG_C(0.8577286100002721), KG_C(0.5141027441932217)},
    {KG_C(0.8314696123025452), KG_C(0.5555702330196022)},
    {KG_C(0.8032075314806449), KG_C(0.5956993044924334)},
    {KG_C(0.773010453362737), KG_C(0.6343932841636455)},
    {KG_C(0.7409511253549591), KG_C(0.6715589548470183)},
    {KG_C(0.7071067811865476), KG_C(0.7071067811865475)},
    {KG_C(0.6715589548470183), KG_C(0.7409511253549591)},
    {KG_C(0.6343932841636455), KG_C(0.773010453362737)},
    {KG_C(0.5956993044924335), KG_C(0.8032075314806448)},
    {KG_C(0.5555702330196023), KG_C(0.8314696123025452)},
    {KG_C(0.5141027441932217), KG_C(0.8577286100002721)},
    {KG_C(0.4713967368259978), KG_C(0.8819212643483549)},
    {KG_C(0.4275550934302822), KG_C(0.9039892931234433)},
    {KG_C(0.38268343236508984), KG_C(0.9238795325112867)},
    {KG_C(0.33688985339222005), KG_C(0.9415440651830208)},
    {KG_C(0.29028467725446233), KG_C(0.9569403357322089)},
    {KG_C(0.24298017990326398), KG_C(0.970031253194544)},
    {KG_C(0.19509032201612833), KG_C(0.9807852804032304)},
    {KG_C(0.14673047445536175), KG_C(0.989176509964781)},
    {KG_C(0.09801714032956077), KG_C(0.9951847266721968)},
    {KG_C(0.049067674327418126), KG_C(0.9987954562051724)},
    {KG_C(0.0), KG_C(1.0)},
    {KG_C(-0.04906767432741801), KG_C(0.9987954562051724)},
    {KG_C(-0.09801714032956065), KG_C(0.9951847266721969)},
    {KG_C(-0.14673047445536164), KG_C(0.989176509964781)},
    {KG_C(-0.1950903220161282), KG_C(0.9807852804032304)},
    {KG_C(-0.24298017990326387), KG_C(0.970031253194544)},
    {KG_C(-0.29028467725446216), KG_C(0.9569403357322089)},
    {KG_C(-0.33688985339221994), KG_C(0.9415440651830208)},
    {KG_C(-0.3826834323650897), KG_C(0.9238795325112867)},
    {KG_C(-0.42755509343028186), KG_C(0.9039892931234434)},
    {KG_C(-0.4713967368259977), KG_C(0.881921264348355)},
    {KG_C(-0.5141027441932217), KG_C(0.8577286100002721)},
    {KG_C(-0.555570233019602), KG_C(0.8314696123025455)},
    {KG_C(-0.5956993044924334), KG_C(0.8032075314806449)},
    {KG_C(-0.6343932841636454), KG_C(0.7730104533627371)},
    {KG_C(-0.6715589548470184), KG_C(0.740951125354959)},
    {KG_C(-0.7071067811865475), KG_C(0.7071067811865476)},
    {KG_C(-0.7409511253549589), KG_C(0.6715589548470186)},
    {KG_C(-0.773010453362737), KG_C(0.6343932841636455)},
    {KG_C(-0.8032075314806448), KG_C(0.5956993044924335)},
    {KG_C(-0.8314696123025453), KG_C(0.5555702330196022)},
    {KG_C(-0.857728610000272), KG_C(0.5141027441932218)},
    {KG_C(-0.8819212643483549), KG_C(0.47139673682599786)},
    {KG_C(-0.9039892931234433), KG_C(0.42755509343028203)},
    {KG_C(-0.9238795325112867), KG_C(0.3826834323650899)},
    {KG_C(-0.9415440651830207), KG_C(0.33688985339222033)},
    {KG_C(-0.9569403357322088), KG_C(0.2902846772544624)},
    {KG_C(-0.970031253194544), KG_C(0.24298017990326407)},
    {KG_C(-0.9807852804032304), KG_C(0.1950903220161286)},
    {KG_C(-0.989176509964781), KG_C(0.1467304744553618)},
    {KG_C(-0.9951847266721968), KG_C(0.09801714032956083)},
    {KG_C(-0.9987954562051724), KG_C(0.049067674327417966)},
    {KG_C(-1.0), KG_C(0.0)},
    {KG_C(-0.9987954562051724), KG_C(-0.049067674327417724)},
    {KG_C(-0.9951847266721969), KG_C(-0.09801714032956059)},
    {KG_C(-0.989176509964781), KG_C(-0.14673047445536158)},
    {KG_C(-0.9807852804032304), KG_C(-0.19509032201612836)},
    {KG_C(-0.970031253194544), KG_C(-0.24298017990326382)},
    {KG_C(-0.9569403357322089), KG_C(-0.2902846772544621)},
    {KG_C(-0.9415440651830208), KG_C(-0.3368898533922201)},
    {KG_C(-0.9238795325112868), KG_C(-0.38268343236508967)},
    {KG_C(-0.9039892931234434), KG_C(-0.4275550934302818)},
    {KG_C(-0.881921264348355), KG_C(-0.47139673682599764)},
    {KG_C(-0.8577286100002721), KG_C(-0.5141027441932216)},
    {KG_C(-0.8314696123025455), KG_C(-0.555570233019602)},
    {KG_C(-0.8032075314806449), KG_C(-0.5956993044924332)},
    {KG_C(-0.7730104533627371), KG_C(-0.6343932841636453)},
    {KG_C(-0.7409511253549591), KG_C(-0.6715589548470184)},
    {KG_C(-0.7071067811865477), KG_C(-0.7071067811865475)},
    {KG_C(-0.6715589548470187), KG_C(-0.7409511253549589)},
    {KG_C(-0.6343932841636459), KG_C(-0.7730104533627367)},
    {KG_C(-0.5956993044924331), KG_C(-0.803207531480645)},
    {KG_C(-0.5555702330196022), KG_C(-0.8314696123025452)},
    {KG_C(-0.5141027441932218), KG_C(-0.857728610000272)},
    {KG_C(-0.47139673682599786), KG_C(-0.8819212643483549)},
    {KG_C(-0.4275550934302825), KG_C(-0.9039892931234431)},
    {KG_C(-0.38268343236509034), KG_C(-0.9238795325112865)},
    {KG_C(-0.33688985339221994), KG_C(-0.9415440651830208)},
    {KG_C(-0.29028467725446244), KG_C(-0.9569403357322088)},
    {KG_C(-0.24298017990326412), KG_C(-0.970031253194544)},
    {KG_C(-0.19509032201612866), KG_C(-0.9807852804032303)},
    {KG_C(-0.1467304744553623), KG_C(-0.9891765099647809)},
    {KG_C(-0.09801714032956045), KG_C(-0.9951847266721969)},
    {KG_C(-0.04906767432741803), KG_C(-0.9987954562051724)},
    {KG_C(0.0), KG_C(-1.0)},
    {KG_C(0.04906767432741766), KG_C(-0.9987954562051724)},
    {KG_C(0.09801714032956009), KG_C(-0.9951847266721969)},
    {KG_C(0.14673047445536194), KG_C(-0.9891765099647809)},
    {KG_C(0.1950903220161283), KG_C(-0.9807852804032304)},
    {KG_C(0.24298017990326376), KG_C(-0.970031253194544)},
    {KG_C(0.29028467725446205), KG_C(-0.9569403357322089)},
    {KG_C(0.3368898533922196), KG_C(-0.9415440651830209)},
    {KG_C(0.38268343236509), KG_C(-0.9238795325112866)},
    {KG_C(0.42755509343028214), KG_C(-0.9039892931234433)},
    {KG_C(0.4713967368259976), KG_C(-0.881921264348355)},
    {KG_C(0.5141027441932216), KG_C(-0.8577286100002722)},
    {KG_C(0.5555702330196018), KG_C(-0.8314696123025455)},
    {KG_C(0.5956993044924329), KG_C(-0.8032075314806453)},
    {KG_C(0.6343932841636456), KG_C(-0.7730104533627369)},
    {KG_C(0.6715589548470183), KG_C(-0.7409511253549591)},
    {KG_C(0.7071067811865474), KG_C(-0.7071067811865477)},
    {KG_C(0.7409511253549589), KG_C(-0.6715589548470187)},
    {KG_C(0.7730104533627367), KG_C(-0.6343932841636459)},
    {KG_C(0.803207531480645), KG_C(-0.5956993044924332)},
    {KG_C(0.8314696123025452), KG_C(-0.5555702330196022)},
    {KG_C(0.857728610000272), KG_C(-0.5141027441932219)},
    {KG_C(0.8819212643483548), KG_C(-0.4713967368259979)},
    {KG_C(0.9039892931234431), KG_C(-0.42755509343028253)},
    {KG_C(0.9238795325112865), KG_C(-0.3826834323650904)},
    {KG_C(0.9415440651830208), KG_C(-0.33688985339222)},
    {KG_C(0.9569403357322088), KG_C(-0.2902846772544625)},
    {KG_C(0.970031253194544), KG_C(-0.24298017990326418)},
    {KG_C(0.9807852804032303), KG_C(-0.19509032201612872)},
    {KG_C(0.9891765099647809), KG_C(-0.1467304744553624)},
    {KG_C(0.9951847266721969), KG_C(-0.0980171403295605)},
    {KG_C(0.9987954562051724), KG_C(-0.04906767432741809)},
};

/* The scan's starts theta_22 (their cos, sin: KG_TG(start_trig); angles only, the list
 * is part of the top FK's worst stack on a Cortex-M4F). */
typedef struct KG_TG(starts) {
    kg_real phi[KG_TG_MAX_CANDIDATES];
    int n, overflow;
} KG_TG(starts);

/* A grid point theta_22 = x with its cos and sin: the scan's points between grid
 * points take their trig from the nearest one by the angle sum (a libm sinf/cosf call
 * costs 100-300 instructions on a Cortex-M4F, this about 20). */
typedef struct KG_TG(base) {
    kg_real x, c, s;
} KG_TG(base);

/* cos, sin of x: the angle sum from b with the Taylor series of the difference where
 * |x - b->x| <= 0.1 (truncation below 3e-17; the scan's points lie within two grid
 * steps, 0.098 rad), libm elsewhere. */
static void KG_TG(trig_near)(const KG_TG(base) *b, kg_real x, kg_real *c, kg_real *s)
{
    const kg_real d = x - b->x;
    if (KG_FABS(d) <= KG_C(0.1)) {
        const kg_real u = d * d;
        const kg_real sd = d + d * u * (KG_C(-1.6666666666666666e-01) +
                                        u * (KG_C(8.3333333333333332e-03) +
                                             u * (KG_C(-1.9841269841269841e-04) +
                                                  u * KG_C(2.7557319223985893e-06))));
        const kg_real cd = KG_C(1.0) + u * (KG_C(-0.5) +
                                            u * (KG_C(4.1666666666666664e-02) +
                                                 u * (KG_C(-1.3888888888888889e-03) +
                                                      u * (KG_C(2.4801587301587302e-05) -
                                                           u * KG_C(2.7557319223985888e-07)))));
        *c = b->c * cd - b->s * sd;
        *s = b->s * cd + b->c * sd;
    } else {
        *c = KG_COS(x);
        *s = KG_SIN(x);
    }
}

/* Both unit vectors (cos, sin) of theta with a cos(theta) + b sin(theta) + c = 0
 * (base -/+ half, as linear_roots) at v[0..1], v[2..3]; returns whether they are real. */
static int KG_TG(branch_pair)(kg_real a, kg_real b, kg_real c, kg_real v[4])
{
    const kg_real hh = KG_SQRT(a * a + b * b);
    const kg_real inv = hh > KG_C(0.0) ? KG_C(1.0) / hh : KG_C(0.0);
    const kg_real arg = -c * inv, cb = a * inv, sb = b * inv;
    const int ok = hh > KG_C(0.0) && KG_FABS(arg) <= KG_C(1.0);
    const kg_real sh = ok ? KG_SQRT(KG_C(1.0) - arg * arg) : KG_C(0.0);
    const kg_real ca = cb * arg, sa = sb * arg, cs = cb * sh, ss = sb * sh;
    v[0] = ca + ss; /* base - half */
    v[1] = sa - cs;
    v[2] = ca - ss; /* base + half */
    v[3] = sa + cs;
    return ok;
}

/* One scan point theta_22 (cos c2, sin s2): the signed D_13 of the four branches
 * (theta_12 branch a, theta_32 branch b) at h[2 a + b]; *ok1, *ok3: whether D_12 = 0
 * and D_23 = 0 have real solutions theta_12, theta_32 there (h only where both).
 * Written out (no loops): the scan's inner loop, 130 calls and more per solve. */
static void KG_TG(branches)(kg_real c2, kg_real s2, const kg_real M12[9], const kg_real M13[9],
                            const kg_real M23[9], kg_real h[4], int *ok1, int *ok3)
{
    kg_real v1[4], v3[4];
    /* theta_12 from (M12 v2) . v1 = 0, theta_32 from (v2^T M23) v3 = 0 (v = (1, c, s)) */
    *ok1 = KG_TG(branch_pair)(M12[3] + M12[4] * c2 + M12[5] * s2,
                              M12[6] + M12[7] * c2 + M12[8] * s2,
                              M12[0] + M12[1] * c2 + M12[2] * s2, v1);
    *ok3 = KG_TG(branch_pair)(M23[1] + c2 * M23[4] + s2 * M23[7],
                              M23[2] + c2 * M23[5] + s2 * M23[8],
                              M23[0] + c2 * M23[3] + s2 * M23[6], v3);
    {
        /* w_b = M13 v3[b]; D_13 of pair (a, b) = v1[a] . w_b */
        const kg_real w00 = M13[0] + M13[1] * v3[0] + M13[2] * v3[1];
        const kg_real w01 = M13[3] + M13[4] * v3[0] + M13[5] * v3[1];
        const kg_real w02 = M13[6] + M13[7] * v3[0] + M13[8] * v3[1];
        const kg_real w10 = M13[0] + M13[1] * v3[2] + M13[2] * v3[3];
        const kg_real w11 = M13[3] + M13[4] * v3[2] + M13[5] * v3[3];
        const kg_real w12 = M13[6] + M13[7] * v3[2] + M13[8] * v3[3];
        h[0] = w00 + v1[0] * w01 + v1[1] * w02;
        h[1] = w10 + v1[0] * w11 + v1[1] * w12;
        h[2] = w00 + v1[2] * w01 + v1[3] * w02;
        h[3] = w10 + v1[2] * w11 + v1[3] * w12;
    }
}

/* Add a start theta_22 = phi unless the list is full. */
static void KG_TG(add)(KG_TG(starts) *st, kg_real phi)
{
    if (st->n >= KG_TG_MAX_CANDIDATES) {
        st->overflow = 1;
        return;
    }
    st->phi[st->n] = phi;
    st->n += 1;
}

/* cos, sin of a start phi: from the grid point nearest it (a scan start lies within two
 * grid steps of the grid point it was found at, most within half a step of some). */
static void KG_TG(start_trig)(kg_real phi, kg_real *c, kg_real *s)
{
    const kg_real step = KG_C(6.2831853071795862) / (kg_real)KG_TG_SCAN;
    const kg_real t = phi / step + KG_C(0.5);
    KG_TG(base) b;
    int j = 0;
    /* starts lie in [-step, 2 pi + 2 step] but for vertex sides (libm then, from j = 0);
     * truncation rounds t in [-0.5, 0) to 0, one step away at most */
    if (t >= KG_C(0.0) && t < KG_C(2.0) * (kg_real)KG_TG_SCAN) {
        j = (int)t;
    }
    b.x = (kg_real)j * step;
    j %= KG_TG_SCAN;
    b.c = KG_TG(grid)[j][0];
    b.s = KG_TG(grid)[j][1];
    KG_TG(trig_near)(&b, phi, c, s);
}

/* Where between lo (both branches real) and hi (one not) a branch ends: bisection. */
static kg_real KG_TG(fold)(kg_real lo, kg_real hi, const kg_real M12[9], const kg_real M13[9],
                           const kg_real M23[9], const KG_TG(base) *b)
{
    int it;
    for (it = 0; it < KG_TG_FOLD_STEPS; ++it) {
        const kg_real mid = KG_C(0.5) * (lo + hi);
        kg_real h[4], cm, sm;
        int ok1, ok3;
        KG_TG(trig_near)(b, mid, &cm, &sm);
        KG_TG(branches)(cm, sm, M12, M13, M23, h, &ok1, &ok3);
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
                             const kg_real M12[9], const kg_real M13[9], const kg_real M23[9],
                             const KG_TG(base) *b)
{
    kg_real x = x0 + (x1 - x0) * h0 / (h0 - h1);
    int it, side = 0;
    for (it = 0; it < KG_TG_REFINE_STEPS && KG_FABS(x1 - x0) > KG_TG_REFINE_TOL; ++it) {
        kg_real h[4], cx, sx;
        int ok1, ok3;
        KG_TG(trig_near)(b, x, &cx, &sx);
        KG_TG(branches)(cx, sx, M12, M13, M23, h, &ok1, &ok3);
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
                          KG_TG(starts) *st)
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
        KG_TG(add)(st, x);
        KG_TG(add)(st, x - w);
        KG_TG(add)(st, x + w);
    }
}

/* cos, sin of point j of a span th0 + j step: the grid table (the whole circle, th0 = 0,
 * step = 2 pi / KG_TG_SCAN) or start_trig (a window). */
static void KG_TG(span_point)(int table, kg_real th0, kg_real step, int j, kg_real cs[2])
{
    if (table) {
        cs[0] = KG_TG(grid)[j % KG_TG_SCAN][0];
        cs[1] = KG_TG(grid)[j % KG_TG_SCAN][1];
    } else {
        KG_TG(start_trig)(th0 + step * (kg_real)j, &cs[0], &cs[1]);
    }
}

/* Starts theta_22 for the float build (see the file's comment) into st over the span
 * th0 + j step, j = 0..n (cells 1..n; point n + 1 only as a neighbour): the whole circle
 * (KG_TG(scan)) or a window (top_window.c). st->overflow is set when more than
 * KG_TG_MAX_CANDIDATES were found. */
static void KG_TG(scan_span)(const kg_real M12[9], const kg_real M13[9], const kg_real M23[9],
                             int table, kg_real th0, kg_real step, int n, KG_TG(starts) *st)
{
    kg_real h[3][4] = {{KG_C(0.0)}}; /* h[2]: this point */
    int ok[3] = {0, 0, 0}, j, k;
    st->n = 0;
    st->overflow = 0;
    for (j = 0; j <= n + 1; ++j) { /* one more: the grid closes the circle */
        const kg_real th = th0 + step * (kg_real)j, prev = th - step;
        kg_real cs[2], cs_next[2];
        KG_TG(base) g; /* the trig of every start near th */
        KG_TG(span_point)(table, th0, step, j, cs);
        g.x = th;
        g.c = cs[0];
        g.s = cs[1];
        int ok1, ok3;
        for (k = 0; k < 4; ++k) {
            h[0][k] = h[1][k];
            h[1][k] = h[2][k];
        }
        ok[0] = ok[1];
        ok[1] = ok[2];
        KG_TG(branches)(cs[0], cs[1], M12, M13, M23, h[2], &ok1, &ok3);
        ok[2] = ok1 && ok3;
        if (j == 0) {
            continue;
        }
        if (ok[1] != ok[2] && j <= n) {
            /* A branch ends in between: start at its end, and treat [end, valid point]
             * as a cell (its sign changes are modes close to the fold). */
            const kg_real f = ok[1] ? KG_TG(fold)(prev, th, M12, M13, M23, &g)
                                    : KG_TG(fold)(th, prev, M12, M13, M23, &g);
            const kg_real other = ok[1] ? prev : th;
            const kg_real *hv = ok[1] ? h[1] : h[2];
            kg_real hf[4], cf, sf;
            int f1, f3;
            kg_real hi[4], inner;
            int i1 = 0, i3 = 0;
            KG_TG(trig_near)(&g, f, &cf, &sf);
            KG_TG(add)(st, f);
            KG_TG(branches)(cf, sf, M12, M13, M23, hf, &f1, &f3);
            for (k = 0; k < 4; ++k) {
                if ((hf[k] < KG_C(0.0)) != (hv[k] < KG_C(0.0))) {
                    const kg_real x = KG_TG(refine)(k, f, other, hf[k], hv[k], M12, M13, M23, &g);
                    KG_TG(add)(st, x);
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
                KG_TG(span_point)(table, th0, step, j + 1, cs_next);
                KG_TG(branches)(cs_next[0], cs_next[1], M12, M13, M23, hi, &i1, &i3); /* th + step */
            }
            for (k = 0; i1 && i3 && k < 4; ++k) {
                if (ok[1]) {
                    KG_TG(vertex)(inner, hi[k], other, hv[k], f, hf[k], st);
                } else {
                    KG_TG(vertex)(f, hf[k], other, hv[k], inner, hi[k], st);
                }
            }
        }
        if (!(ok[1] && ok[2]) || j > n) {
            continue;
        }
        for (k = 0; k < 4; ++k) { /* sign changes: the zero inside */
            const kg_real a = h[1][k], b = h[2][k];
            if ((a < KG_C(0.0)) != (b < KG_C(0.0))) {
                const kg_real x = KG_TG(refine)(k, prev, th, a, b, M12, M13, M23, &g);
                KG_TG(add)(st, x);
            }
        }
        if (!ok[0] || j < 2) {
            continue;
        }
        for (k = 0; k < 4; ++k) { /* local minima of |D_13| (vertex tests again) */
            const kg_real m = KG_FABS(h[1][k]);
            if (m <= KG_FABS(h[0][k]) && m <= KG_FABS(h[2][k])) {
                KG_TG(vertex)(prev - step, h[0][k], prev, h[1][k], th, h[2][k], st);
            }
        }
    }
}

/* The whole circle: the 128-point grid. */
static void KG_TG(scan)(const kg_real M12[9], const kg_real M13[9], const kg_real M23[9],
                        KG_TG(starts) *st)
{
    KG_TG(scan_span)(M12, M13, M23, 1, KG_C(0.0), KG_C(6.2831853071795862) / (kg_real)KG_TG_SCAN,
                     KG_TG_SCAN, st);
}
#endif /* KG_USE_FLOAT */

