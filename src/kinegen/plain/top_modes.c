/* Every mode of the top module: the starts of top_global.c (roots of the resultant in
 * double, the theta_22 scan in float), each polished on the loop closures, accepted by
 * its residual and accuracy, deduplicated (the C twin of plain/top_fk.py's
 * top_candidates and top_fk_all).
 * The including file defines the derived kernels KG_P(k_top_constraints_trig),
 * KG_P(k_top_pair_forms), KG_P(k_top_fk_terms) and, in double, KG_P(k_top_biquadratic),
 * KG_P(k_top_resultant_x1) and the root finder KG_P(t_real_roots_cascade) (roots.c,
 * degree TOP_POLY_DEGREE, unit); TOP_POLY_DEGREE, TOP_ROTATE_T, TOP_RESIDUAL_SCALE,
 * HOME_DET_TOP_SIGN; the settings KG_TOP_*, KG_NEWTON_*, KG_SINGULAR_TOL; the scalar
 * math; results.c, linalg3.c, step_trig.c, top_newton.c, top_global.c.
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

#define KG_TOP_SLOTS KG_U(TOP_MODES)
#define KG_TOP_KNOWN_STEPS 4 /* polish steps after which a copy is looked for */
#ifndef KG_USE_FLOAT
/* The least half-width between a touch point's side starts (in u, |u| <= 1): two
 * modes closer are one after the dedupe anyway (KG_TOP_DEDUPE_TOL, 1e-7 rad). */
#define TOP_TWIN_MIN KG_C(1e-8)
/* |P| >= this x max|coefficient| on [-1, 1] proves no root there (tg_unit_root_free):
 * a thousand times P's own error */
#define TOP_ROOT_FREE_TOL KG_C(1e-10)
#endif

/* gamma: a Lipschitz constant of J = dD/dtheta_i2 in the inf-norm, from the pair forms
 * D_ij = v_i^T M v_j (v = (1, cos, sin), v' and v'' unit vectors in the last two
 * entries): a row's second derivatives are v_i''^T M v_j, v_i'^T M v_j' and
 * v_i^T M v_j'', bounded by |M[1:, 0]| + s, s and |M[0, 1:]| + s (s: the spectral norm of
 * M[1:, 1:]), and ||J(x) - J(y)||_inf <= max over rows of (|H_ii| + 2 |H_ij| + |H_jj|)
 * ||x - y||_inf. */
static kg_real KG_P(top_gamma)(const kg_real m12[9], const kg_real m13[9], const kg_real m23[9])
{
    const kg_real *ms[3] = {m12, m13, m23};
    kg_real worst = KG_C(0.0);
    int p;
    for (p = 0; p < 3; ++p) {
        const kg_real *M = ms[p];
        const kg_real f2 = M[4] * M[4] + M[5] * M[5] + M[7] * M[7] + M[8] * M[8];
        const kg_real dt = M[4] * M[8] - M[5] * M[7];
        const kg_real disc = f2 * f2 - KG_C(4.0) * dt * dt;
        const kg_real sigma = KG_SQRT(KG_C(0.5) * (f2 + KG_SQRT(disc > KG_C(0.0) ? disc : KG_C(0.0))));
        const kg_real col = KG_SQRT(M[3] * M[3] + M[6] * M[6]);
        const kg_real row = KG_SQRT(M[1] * M[1] + M[2] * M[2]);
        /* 1e-6 + 32 eps relative: sigma's and (float) the pair forms' own rounding, on the
         * safe side (about 1.2e-6 in float) */
        const kg_real g = (col + row + KG_C(4.0) * sigma) * (KG_C(1.0) + KG_C(1e-6) + KG_C(32.0) * KG_EPS);
        worst = g > worst ? g : worst;
    }
    return worst;
}

/* The top FK's modes: every polished, accepted, distinct solution. cos/sin of theta_i2
 * are kept (the pose kernels take them; the angles only for output), det of
 * dD/dtheta_i2 at the solution (rule 4), accuracy = |J^-1 D|_inf there [rad] and reach,
 * the radius about it from which Newton provably converges to it (top_reach; 0: none
 * proven; reach_max the largest), gamma = top_gamma of the row (set with cos1, sin1). */
typedef struct KG_P(top_set) {
    kg_real cos1[3], sin1[3], gamma;
    kg_real cos2[KG_TOP_SLOTS][3], sin2[KG_TOP_SLOTS][3];
    kg_real det[KG_TOP_SLOTS], accuracy[KG_TOP_SLOTS], reach[KG_TOP_SLOTS], reach_max;
#ifndef KG_USE_FLOAT
    kg_real alone[KG_TOP_SLOTS]; /* no other root within this of it (the side starts') */
#endif
    int n, overflow;
} KG_P(top_set);

/* radii[0], reach: the radius [rad, inf-norm] about an accepted iterate x_f (J its
 * Jacobian, acc its next Newton step) within which every start converges under Newton
 * to the same root x*: with eta = acc + beta eps TOP_NOISE (D's rounding) and h = beta
 * gamma eta <= 1/4 (beta = ||J^-1||), Kantorovich puts x* within 2 eta of x_f and
 * ||J(x*)^-1|| <= beta* = beta / (1 - 2 h); Newton converges to x* from within
 * 1 / (2 beta* gamma) of x* (Dennis and Schnabel, Theorem 5.2.1; gamma bounds J's
 * Lipschitz constant everywhere). So a start within reach = (1 - 2h) / (2 beta gamma) -
 * 2 eta of x_f would only find x* again: top_from_root skips it (the polish's result is
 * then a copy the dedupe drops). radii[1], alone: Kantorovich's uniqueness radius about
 * x_f, t** = (1 + sqrt(1 - 2h)) / (beta gamma) (h <= 1/2): no other root within it. 0
 * where not proven. */
static void KG_P(top_reach)(const kg_real J[9], kg_real acc, kg_real gamma, kg_real radii[2])
{
    const kg_real beta = KG_P(inv_norm3)(J);
    const kg_real eta = acc + beta * KG_EPS * TOP_NOISE;
    const kg_real bg = beta * gamma, h = bg * eta;
    const kg_real reach = (KG_C(1.0) - KG_C(2.0) * h) / (KG_C(2.0) * bg) - KG_C(2.0) * eta;
    radii[0] = h <= KG_C(0.25) && reach > KG_C(0.0) ? reach : KG_C(0.0);
    radii[1] = h <= KG_C(0.5) ? (KG_C(1.0) + KG_SQRT(KG_C(1.0) - KG_C(2.0) * h)) / bg : KG_C(0.0);
}

/* Whether a start (cos2, sin2) lies within radius[j] of some mode j of the set (radius
 * the reach: Newton from it would find that mode again; or alone: no other root that
 * near). |d theta| <= (pi / 2) |chord| <= (pi / 2) (|d cos| + |d sin|) for wrapped
 * differences up to pi. */
static int KG_P(top_within)(const KG_P(top_set) *set, const kg_real *radius,
                             const kg_real cos2[3], const kg_real sin2[3])
{
    int j, i;
    for (j = 0; j < set->n; ++j) {
        /* (pi / 2) d < radius, leg by leg: most modes differ in the first leg tried */
        const kg_real r = radius[j] * KG_C(0.63661977236758134);
        for (i = 0; i < 3; ++i) {
            const kg_real di = KG_FABS(cos2[i] - set->cos2[j][i]) + KG_FABS(sin2[i] - set->sin2[j][i]);
            if (!(di < r)) {
                break; /* (also where reach is 0: none proven) */
            }
        }
        if (i == 3) {
            return 1;
        }
    }
    return 0;
}

/* (c, s) = cos/sin(x) becomes cos/sin(x - h), x itself unknown (the polish carries cos
 * and sin only: a start's angles would cost an atan2 and an acos each): step_trig's
 * Taylor rotation for a short step, else the rotation by libm's cos/sin of h (of h
 * wrapped beyond 64 rad, of 0 beyond 2^20 rad, as step_trig bounds a wild step's cost). */
static void KG_P(top_rotate)(kg_real h, kg_real *c, kg_real *s)
{
    if (KG_FABS(h) <= KG_SMALL_STEP) {
        kg_real x = KG_C(0.0);
        KG_P(step_trig)(&x, h, c, s);
    } else {
        const kg_real ah = KG_FABS(h);
        const kg_real r = ah > KG_C(64.0) ? (ah <= KG_C(1048576.0) ? KG_P(wrap)(h) : KG_C(0.0)) : h;
        const kg_real ch = KG_COS(r), sh = KG_SIN(r), cn = *c * ch + *s * sh;
        *s = *s * ch - *c * sh;
        *c = cn;
    }
}

/* Newton on Eq. 25 from a back-substituted start (cos2/sin2 given), then the test of
 * the final iterate: residual max|D| <= KG_TOP_RESIDUAL_TOL x the D scale and the next
 * Newton step |J^-1 D| <= KG_TOP_ACCURACY_TOL (converged; NumPy: _top_candidates).
 * Returns 1 (accepted; det, accuracy, reach filled) or 0; with known_stop, -1 as soon as
 * an iterate enters a mode's reach (top_known): Newton would end in that mode, a copy
 * (on the float build's worst rows most polishes were such copies, 3-6 steps each). */
static int KG_P(top_polish)(const KG_P(top_set) *set, kg_real cos2[3],
                              kg_real sin2[3], kg_real *det_out, kg_real *accuracy,
                              kg_real radii[2], int known_stop)
{
    kg_real D[3], J[9], det[1], step[3], res = KG_C(0.0), acc = KG_C(0.0);
    kg_real last = KG_NEWTON_STEP_TOL;
    int it, i;
    for (it = 1; it <= KG_TOP_POLISH_ITER; ++it) {
        kg_real jmax = KG_C(0.0), smax = KG_C(0.0);
        KG_P(k_top_constraints_trig)(set->cos1, set->sin1, cos2, sin2, D, J, det);
        for (i = 0; i < 9; ++i) {
            jmax = KG_FABS(J[i]) > jmax ? KG_FABS(J[i]) : jmax;
        }
        if (KG_FABS(det[0]) <= KG_SINGULAR_TOL * jmax * jmax * jmax || !KG_P(solve3)(J, D, step)) {
            break; /* singular here: the final test decides (as NumPy) */
        }
        for (i = 0; i < 3; ++i) {
            KG_P(top_rotate)(step[i], &cos2[i], &sin2[i]);
            smax = KG_FABS(step[i]) > smax ? KG_FABS(step[i]) : smax;
        }
        if (last <= KG_NEWTON_NEAR && smax * smax <= KG_NEWTON_STEP_TOL * last) {
            break;
        }
        /* (only in the first steps, where the copies end (3 of 4 within 3 steps), and while
         * the step is as small as a reach: near a root the step is about the distance to
         * it; checking every mode at every step cost more than it saved) */
        if (known_stop && it <= KG_TOP_KNOWN_STEPS && smax <= KG_C(2.0) * set->reach_max &&
            KG_P(top_within)(set, set->reach, cos2, sin2)) {
            return -1;
        }
        last = smax;
    }
    KG_P(k_top_constraints_trig)(set->cos1, set->sin1, cos2, sin2, D, J, det);
    if (!KG_P(solve3)(J, D, step)) {
        return 0;
    }
    for (i = 0; i < 3; ++i) {
        res = KG_FABS(D[i]) > res ? KG_FABS(D[i]) : res;
        acc = KG_FABS(step[i]) > acc ? KG_FABS(step[i]) : acc;
    }
    *det_out = det[0];
    *accuracy = acc;
    KG_P(top_reach)(J, acc, set->gamma, radii);
    return res <= KG_TOP_RESIDUAL_TOL * TOP_RESIDUAL_SCALE && acc <= KG_TOP_ACCURACY_TOL &&
           KG_P(finite)(cos2, 3) && KG_P(finite)(sin2, 3);
}

/* Keep an accepted mode unless one already held has the same angles (within
 * KG_TOP_DEDUPE_TOL and their accuracies, compared through cos and sin). More distinct modes than slots:
 * overflow (the elimination has degenerated; never seen). */
static void KG_P(top_keep)(KG_P(top_set) *set, const kg_real cos2[3], const kg_real sin2[3],
                             kg_real det, kg_real accuracy, const kg_real radii[2])
{
    int j, i;
    for (j = 0; j < set->n; ++j) {
        /* Each copy is off by about its accuracy (more near a singularity, where two
         * modes approach: float polishes them to 1e-4 rad there). */
        const kg_real tol = KG_TOP_DEDUPE_TOL + KG_C(4.0) * (accuracy + set->accuracy[j]);
        int same = 1;
        for (i = 0; i < 3; ++i) {
            same = same && KG_FABS(cos2[i] - set->cos2[j][i]) < tol &&
                   KG_FABS(sin2[i] - set->sin2[j][i]) < tol;
        }
        if (same) {
            return;
        }
    }
    if (set->n >= KG_TOP_SLOTS) {
        set->overflow = 1;
        return;
    }
    KG_P(copy)(set->cos2[set->n], cos2, 3);
    KG_P(copy)(set->sin2[set->n], sin2, 3);
    set->det[set->n] = det;
    set->accuracy[set->n] = accuracy;
    set->reach[set->n] = radii[0];
    set->reach_max = radii[0] > set->reach_max ? radii[0] : set->reach_max;
#ifndef KG_USE_FLOAT
    set->alone[set->n] = radii[1];
#endif
    set->n += 1;
}

/* Back-substitute a root theta_22 (cos c2, sin s2) and polish the pairs that nearly
 * close D_13 (the smallest, and every one below KG_TOP_PAIR_TOL x the scale: polishing
 * only the pair whose D_13 the float scan saw vanish loses modes, 219 against 11 of
 * tests/test_c_top_fk_all.py's 3,254 rows; Newton from the others finds them). */
static void KG_P(top_from_root)(KG_P(top_set) *set, kg_real c2, kg_real s2,
                                  const kg_real m12[9], const kg_real m13[9], const kg_real m23[9],
                                  int side)
{
    kg_real cs1[2][2], cs3[2][2], d13[4], dmin;
    int k;
    KG_P(tg_back_substitute)(c2, s2, m12, m13, m23, cs1, cs3, d13);
    dmin = d13[0];
    for (k = 1; k < 4; ++k) {
        dmin = d13[k] < dmin ? d13[k] : dmin;
    }
    for (k = 0; k < 4; ++k) {
        const int a = k / 2, b = k % 2;
        kg_real cos2[3], sin2[3], det, acc, radii[2];
        if (!(d13[k] <= dmin || d13[k] <= KG_TOP_PAIR_TOL * TOP_RESIDUAL_SCALE)) {
            continue;
        }
        cos2[0] = cs1[a][0];
        sin2[0] = cs1[a][1];
        cos2[1] = c2;
        sin2[1] = s2;
        cos2[2] = cs3[b][0];
        sin2[2] = cs3[b][1];
        /* a start in a known mode's reach finds it again: no polish (5 of 6 starts on
         * bench_c.py's rows, where the modes crowd together) */
        if (!(KG_P(finite)(cos2, 3) && KG_P(finite)(sin2, 3)) ||
            KG_P(top_within)(set, set->reach, cos2, sin2)) {
            continue;
        }
#ifndef KG_USE_FLOAT
        /* a side start of a touch point is there for a twin: none lies within a known
         * mode's uniqueness radius. (Near type-II singularities the side starts are
         * dear, 24 slow steps each, but they find modes: on the target benchmark's
         * 8,749 rows 27 of the 41 NumPy modes C missed; with 10-16 steps 7-15 of them.) */
        if (side && KG_P(top_within)(set, set->alone, cos2, sin2)) {
            continue;
        }
#else
        (void)side;
#endif
        if (KG_P(top_polish)(set, cos2, sin2, &det, &acc, radii, 1) == 1) {
            KG_P(top_keep)(set, cos2, sin2, det, acc, radii);
        }
    }
}

/* Every real mode of active angles theta1 (NumPy: _top_candidates): P(x2) from the
 * derived kernels, its real roots by the derivative cascade (critical points where P
 * nearly touches zero included: two modes sharing nearly one theta_22), the root at
 * x2 = inf (theta_22 = OFFSET + pi) when P's leading coefficient nearly vanishes, then
 * back-substitution, polish, test and dedupe. */
static int KG_P(top_candidates)(const kg_real theta1[3], KG_P(top_set) *set, KG_P(fail) *fail)
{
    kg_real m12[9], m13[9], m23[9];
#ifdef KG_USE_FLOAT
    KG_P(tg_starts) starts;
#else
    kg_real e12[9], e13[9], e23[9], R[25], coeffs[TOP_POLY_DEGREE + 1], roots[TOP_POLY_DEGREE];
    kg_real widths[TOP_POLY_DEGREE];
    kg_real scale = KG_C(0.0);
    int pass;
#endif
    int status, k, i;
#ifndef KG_USE_FLOAT
    int n_roots;
#endif
    set->n = 0;
    set->overflow = 0;
    set->reach_max = KG_C(0.0);
    status = KG_P(check_top_inputs)(theta1, 0, fail);
    if (status != KG_U(OK)) {
        return status;
    }
    for (i = 0; i < 3; ++i) {
        set->cos1[i] = KG_COS(theta1[i]);
        set->sin1[i] = KG_SIN(theta1[i]);
    }
    KG_P(k_top_pair_forms)(set->cos1, set->sin1, m12, m13, m23);
    set->gamma = KG_P(top_gamma)(m12, m13, m23);
#ifdef KG_USE_FLOAT
    /* Float: starts from the theta_22 scan of the back-substituted branches (the file
     * top_global.c says why not P's roots). */
    KG_P(tg_scan)(m12, m13, m23, &starts);
    set->overflow = starts.overflow;
    for (k = 0; k < starts.n; ++k) {
        kg_real c2, s2;
        KG_P(tg_start_trig)(starts.phi[k], &c2, &s2);
        KG_P(top_from_root)(set, c2, s2, m12, m13, m23, 0);
    }
#else
    KG_P(k_top_biquadratic)(set->cos1, set->sin1, e12, e13, e23);
    KG_P(k_top_resultant_x1)(e12, e13, R);
    if (KG_P(tg_coefficients)(R, e23, TOP_ROTATE_T, coeffs)) {
        for (i = 0; i <= TOP_POLY_DEGREE; ++i) {
            scale = KG_FABS(coeffs[i]) > scale ? KG_FABS(coeffs[i]) : scale;
        }
    }
    if (!(scale >= KG_SINGULAR_TOL) || !KG_P(finite)(coeffs, TOP_POLY_DEGREE + 1)) {
        return KG_P(fail_with)(fail, KG_U(SINGULAR), 0, KG_U(LIMIT_NONE));
    }
    /* Roots in u = tan(theta_22 / 2) (the resultant turned by -OFFSET: the modes' theta_22
     * lie around +-pi/2 .. +-pi, the roots near |u| = 1): those in [-1, 1], then those
     * of the reverse y^16 Q(1/y), u = 1 / y; y = 0 is the root theta_22 = pi. Q is known
     * best on the unit circle (its values there give it). Roots the finder could not
     * certify are still candidates: the polish decides. */
    for (pass = 0; pass < 2; ++pass) {
        if (pass == 0 && KG_P(tg_unit_root_free)(coeffs, TOP_ROOT_FREE_TOL)) {
            continue; /* no mode with |theta_22| <= pi / 2 (the workspace's rule: 2 % of
                       * tests/test_c_top_fk_all.py's rows have one): half the roots' cost */
        }
        if (pass == 1) {
            for (i = 0; i < (TOP_POLY_DEGREE + 1) / 2; ++i) {
                const kg_real t = coeffs[i];
                coeffs[i] = coeffs[TOP_POLY_DEGREE - i];
                coeffs[TOP_POLY_DEGREE - i] = t;
            }
        }
        n_roots = 0;
        (void)KG_P(t_real_roots_cascade)(coeffs, roots, &n_roots, widths);
        for (k = 0; k < 3 * n_roots; ++k) {
            /* A touch point (a critical point where P nearly vanishes: two modes sharing
             * nearly one theta_22, whose pair rounding may have turned complex) starts
             * on both sides too, at its quadratic model's half-width: from the one point
             * between them Newton finds one twin only (2 of 25,000 default-geometry rows
             * lost one twin 3e-5 rad away; NumPy's cluster starts find both). The sides
             * come after every root of the pass (k >= n_roots), so that the modes found
             * from those can rule most of them out (top_from_root). */
            const int r = k % n_roots, sk = k / n_roots;
            const kg_real side = sk == 0 ? KG_C(0.0) : (sk == 1 ? KG_C(-1.0) : KG_C(1.0));
            const kg_real wk = widths[r], half = wk > TOP_TWIN_MIN ? wk : TOP_TWIN_MIN;
            /* theta_22 = 2 atan(u): cos/sin rational in u (pass 0) or y = 1/u. */
            const kg_real u = roots[r] + side * half, w = KG_C(1.0) / (KG_C(1.0) + u * u);
            const kg_real c2 = (pass == 0 ? KG_C(1.0) - u * u : u * u - KG_C(1.0)) * w;
            const kg_real s2 = KG_C(2.0) * u * w;
            if ((sk == 0 || wk > KG_C(0.0)) && isfinite(u) && (pass == 0 || KG_FABS(u) < KG_C(1.0))) {
                KG_P(top_from_root)(set, c2, s2, m12, m13, m23, sk != 0);
            }
        }
    }
#endif
    if (set->overflow) {
        return KG_P(fail_with)(fail, KG_U(SINGULAR), 0, KG_U(LIMIT_NONE));
    }
    if (set->n == 0) {
        return KG_P(fail_with)(fail, KG_U(UNREACHABLE), 0, KG_U(LIMIT_NONE));
    }
    return KG_U(OK);
}

/* Mode j's pose6 (psi_z on its principal branch), limit terms and whether it is the
 * working mode (docs/conventions.md top rules 1-4, on the kernel's own psi_z). */
static int KG_P(top_mode_pose)(const KG_P(top_set) *set, int j, kg_real pose6[6],
                                 KG_P(top_terms) *limits)
{
    kg_real knee[3], s_above[3], cos_sum[1];
    int i, mode;
    KG_P(k_top_fk_terms)(set->cos1, set->sin1, set->cos2[j], set->sin2[j], pose6, knee,
                           s_above, limits->cos_tilt, limits->link_c, cos_sum);
    mode = pose6[2] > KG_C(0.0) && KG_FABS(pose6[5]) < KG_C(0.5) * KG_PI &&
           cos_sum[0] > KG_C(0.0) && set->det[j] * HOME_DET_TOP_SIGN > KG_C(0.0);
    for (i = 0; i < 3; ++i) {
        mode = mode && knee[i] > KG_C(0.0) && s_above[i] > KG_C(0.0);
    }
    /* R_x(a + pi) R_y(pi - b) R_z(c + pi) = R_x(a) R_y(b) R_z(c): the other Euler triple
     * of the same rotation where |psi_z| > pi/2 (rule 3's principal branch). */
    if (KG_FABS(pose6[5]) > KG_C(0.5) * KG_PI) {
        pose6[3] = KG_P(wrap)(pose6[3] + KG_PI);
        pose6[4] = KG_P(wrap)(KG_PI - pose6[4]);
        pose6[5] = KG_P(wrap)(pose6[5] + KG_PI);
    }
    return mode;
}

int KG_P(top_fk_all)(const kg_real theta1[3], kg_real poses[KG_U(TOP_MODES)][3],
                      kg_real theta2[KG_U(TOP_MODES)][3], kg_real accuracy[KG_U(TOP_MODES)],
                      int *n_modes, KG_P(fail) *fail)
{
    KG_P(top_set) set;
    int j, i;
    const int status = KG_P(top_candidates)(theta1, &set, fail);
    if (status != KG_U(OK)) {
        return status;
    }
    for (j = 0; j < set.n; ++j) {
        kg_real pose6[6];
        KG_P(top_terms) limits;
        (void)KG_P(top_mode_pose)(&set, j, pose6, &limits);
        KG_P(copy)(poses[j], pose6 + 2, 3);
        for (i = 0; theta2 != 0 && i < 3; ++i) {
            theta2[j][i] = KG_ATAN2(set.sin2[j][i], set.cos2[j][i]);
        }
        if (accuracy != 0) {
            accuracy[j] = set.accuracy[j];
        }
    }
    if (n_modes != 0) {
        *n_modes = set.n;
    }
    return KG_P(fail_with)(fail, KG_U(OK), 0, KG_U(LIMIT_NONE));
}
