/* The float top FK with a previous state where the tracking certificate declines: the
 * modes that could be nearer previous than the tracked one, found by a theta_22 scan of
 * a window instead of the whole circle (docs/top_fk.md, "The float fallback").
 * The including file defines the derived kernel KG_P(k_top_ik_terms); the geometry
 * constants active_zero, top_ff_l_1, top_ff_l_2, top_ff_zero_cos, top_ff_zero_sin,
 * TOP_POSE_PER_RAD, L_2_MAX, TOP_POSE_ROUNDING, LENGTH_UNIT, KG_TG_SCAN; the scalar math;
 * results.c, top_newton.c, top_global.c (scan_span), top_modes.c, top_tracking.c
 * (top_distance); KG_TOP_PAIR_TOL, TOP_RESIDUAL_SCALE.
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

#ifdef KG_USE_FLOAT
#define KG_TOP_WINDOW_MAX KG_C(0.5) /* rad: a wider theta_22 window scans the whole circle */
#ifndef KG_TOP_WINDOW_CELLS
#define KG_TOP_WINDOW_CELLS 24
#endif
#ifndef KG_TOP_WINDOW_GRID
#define KG_TOP_WINDOW_GRID KG_C(0.125)
#endif
#define KG_TOP_WINDOW_RHO0 KG_C(10.0) /* mm: the first window where Newton finds no mode */
#define KG_TOP_WINDOW_PASSES 3

/* Passive angles of a top pose in whichever mode it lies (not only the working one, as
 * top_ik_full): per leg the knee branch theta_i1 + o_i = +-acos(k1) - elev nearest the
 * given theta1 (k1, elev are of the physical angle, theta1 the encoder reading), and its
 * theta_i2 = -+acos(k2) - elev (Eq. 20). Also the S joint in leg 2's plane (radial from
 * the base joint, height: n (cos elev, sin elev), n = l_1 k1 + l_2 k2) at s2_prev.
 * Returns 0 where out of reach. */
static int KG_P(top_seed_of)(const kg_real pose[3], const kg_real theta1[3], kg_real th2[3],
                             kg_real s2_prev[2])
{
    kg_real k1[3], k2[3], elev[3], ce[3], se[3], n;
    int i;
    KG_P(k_top_ik_terms)(pose, k1, k2, elev, ce, se);
    for (i = 0; i < 3; ++i) {
        kg_real a1, a2, physical;
        if (!(KG_FABS(k1[i]) <= KG_C(1.0) && KG_FABS(k2[i]) <= KG_C(1.0)) || !isfinite(elev[i])) {
            return 0;
        }
        a1 = KG_ACOS(k1[i]);
        a2 = KG_ACOS(k2[i]);
        physical = theta1[i] + active_zero[i];
        if (KG_FABS(KG_P(wrap)(a1 - elev[i] - physical)) <= KG_FABS(KG_P(wrap)(-a1 - elev[i] - physical))) {
            th2[i] = -a2 - elev[i];
        } else {
            th2[i] = a2 - elev[i];
        }
    }
    n = top_ff_l_1[1][0] * k1[1] + top_ff_l_2[1][0] * k2[1];
    s2_prev[0] = n * ce[1];
    s2_prev[1] = n * se[1];
    return 1;
}

/* Whether an unaccepted polish ended near a root (max |D| within KG_TOP_PAIR_TOL of the
 * scale, as the starts the scan keeps): it stalled there rather than wandered off. */
static int KG_P(top_stalled)(const KG_P(top_set) *set, const kg_real cos2[3], const kg_real sin2[3])
{
    kg_real D[3], J[9], det[1];
    KG_P(k_top_constraints_trig)(set->cos1, set->sin1, cos2, sin2, D, J, det);
    return KG_FABS(D[0]) <= KG_TOP_PAIR_TOL * TOP_RESIDUAL_SCALE &&
           KG_FABS(D[1]) <= KG_TOP_PAIR_TOL * TOP_RESIDUAL_SCALE &&
           KG_FABS(D[2]) <= KG_TOP_PAIR_TOL * TOP_RESIDUAL_SCALE;
}

/* Where the modes nearer previous than distance d (+ e) can be: the pose error of a mode
 * of accuracy acc (e), and the S-joint radius rho = 2.2 (d + e) (see below). */
static kg_real KG_P(top_window_rho)(kg_real d, kg_real acc)
{
    return KG_C(2.2) * (d + TOP_POSE_PER_RAD * L_2_MAX * KG_C(4.0) * acc + TOP_POSE_ROUNDING);
}

/* The set's mode nearest prev6 (its index, *rho the radius that holds every nearer one),
 * or -1 for an empty set. */
static int KG_P(top_window_nearest)(const KG_P(top_set) *set, const kg_real prev6[6], kg_real *rho)
{
    kg_real out[6], best = (kg_real)INFINITY;
    KG_P(top_terms) limits;
    int j, chosen = -1;
    for (j = 0; j < set->n; ++j) {
        kg_real d;
        (void)KG_P(top_mode_pose)(set, j, out, &limits);
        d = KG_SQRT(KG_P(top_distance)(out, prev6));
        if (d < best) { /* NaN never */
            best = d;
            chosen = j;
        }
    }
    if (chosen >= 0) {
        *rho = KG_P(top_window_rho)(best, set->accuracy[chosen]);
    }
    return chosen;
}

/* The mode set of the fallback, or 0 (the caller scans the whole circle).
 *
 * Every mode nearer previous than a mode x of distance d (its true root's; x's pose
 * within e = TOP_POSE_PER_RAD l_2,max 4 accuracy + TOP_POSE_ROUNDING of it) is within
 * d + e, so each of its S joints within 2 (d + e) of previous's (an S joint moves by at
 * most 2 x the metric distance between two poses, docs/top_fk.md "Tracking"), in the
 * leg's plane. Leg 2's S joint lies on the circle of radius l_2 about its knee (fixed by
 * theta_21): |S - S_prev|^2 = A^2 + l_2^2 - 2 l_2 A cos(theta_22 + psi), (A, psi) the polar
 * form of S_prev - knee, so theta_22 lies within acos(kappa), kappa = (A^2 + l_2^2 -
 * rho^2) / (2 l_2 A), of -psi for rho = 2 (d + e) (x 1.1: the rounding here, and a
 * platform radius up to 1.1 x the metric's). That window (widened by two scan steps each
 * side, KG_TOP_WINDOW_CELLS across, spacing at most KG_TOP_WINDOW_GRID of the global
 * grid's) is scanned as the whole circle is.
 *
 * x: the mode Newton finds from previous's passive angles (as the global path adds it);
 * where there is none (near singularities), a window of rho = KG_TOP_WINDOW_RHO0. After
 * a window's scan, if the nearest mode found needs a radius within the window's, the set
 * is complete (every nearer mode was in it); else the next window takes that radius (or
 * 4 x this one where nothing was found). *doubt: Newton from previous stalled near a
 * root (top_fk6_global refuses then). 0 where a window is wider than
 * KG_TOP_WINDOW_MAX (the whole scan costs no more) or x's own theta_22 is not inside the
 * first (a consistency check; never seen). */
static int KG_P(top_window_candidates)(const kg_real theta1[3], const kg_real previous[3],
                                       const kg_real prev6[6], KG_P(top_set) *set, int *doubt)
{
    const kg_real l1 = top_ff_l_1[1][0], l2 = top_ff_l_2[1][0];
    const kg_real grid_step = KG_C(6.2831853071795862) / (kg_real)KG_TG_SCAN;
    kg_real m12[9], m13[9], m23[9], th2[3], c2[3], s2[3], det, acc, radii[2], s_prev[2];
    kg_real rho = KG_TOP_WINDOW_RHO0 * LENGTH_UNIT, need, cp, sp, r, hh, a, center;
    KG_P(tg_starts) starts;
    int i, k, pass, have_x = 0;
    set->n = 0;
    set->overflow = 0;
    set->reach_max = KG_C(0.0);
    if (KG_P(check_top_inputs)(theta1, 0, 0) != KG_U(OK)) {
        return 0;
    }
    for (i = 0; i < 3; ++i) {
        set->cos1[i] = KG_COS(theta1[i]);
        set->sin1[i] = KG_SIN(theta1[i]);
    }
    KG_P(k_top_pair_forms)(set->cos1, set->sin1, m12, m13, m23);
    set->gamma = KG_P(top_gamma)(m12, m13, m23);
    if (!KG_P(top_seed_of)(previous, theta1, th2, s_prev)) {
        return 0; /* previous out of reach: no S joint to center on */
    }
    for (i = 0; i < 3; ++i) {
        c2[i] = KG_COS(th2[i]);
        s2[i] = KG_SIN(th2[i]);
    }
    if (KG_P(top_polish)(set, c2, s2, &det, &acc, radii, 0)) {
        KG_P(top_keep)(set, c2, s2, det, acc, radii);
        have_x = KG_P(top_window_nearest)(set, prev6, &rho) == 0;
        if (!have_x) {
            return 0; /* its pose is not finite */
        }
    } else {
        /* stalled near a root: two modes meet there; the caller refuses (as the whole
         * circle's path does) after the choice */
        *doubt = KG_P(top_stalled)(set, c2, s2);
    }
    /* leg 2's knee at theta_21 (its physical angle) and S_prev - knee */
    cp = set->cos1[1] * top_ff_zero_cos[1][0] - set->sin1[1] * top_ff_zero_sin[1][0];
    sp = set->sin1[1] * top_ff_zero_cos[1][0] + set->cos1[1] * top_ff_zero_sin[1][0];
    r = s_prev[0] - l1 * cp;
    hh = s_prev[1] + l1 * sp;
    a = KG_SQRT(r * r + hh * hh);
    center = -KG_ATAN2(hh, r);
    center = center < KG_C(0.0) ? center + KG_C(6.2831853071795862) : center; /* the grid's range */
    for (pass = 0; pass < KG_TOP_WINDOW_PASSES; ++pass) {
        const kg_real kappa = (a * a + l2 * l2 - rho * rho) / (KG_C(2.0) * l2 * a);
        kg_real half, step;
        int cells;
        if (!(kappa > KG_C(-1.0) && kappa < KG_C(1.0))) {
            return 0; /* the whole circle (or S_prev on the knee) */
        }
        half = KG_ACOS(kappa);
        if (!(half <= KG_TOP_WINDOW_MAX)) {
            return 0;
        }
        if (pass == 0 && have_x &&
            !(KG_FABS(KG_P(wrap)(KG_ATAN2(set->sin2[0][1], set->cos2[0][1]) - center)) <= half)) {
            return 0;
        }
        step = KG_C(2.0) * half / (kg_real)KG_TOP_WINDOW_CELLS;
        step = step < KG_TOP_WINDOW_GRID * grid_step ? step : KG_TOP_WINDOW_GRID * grid_step;
        cells = (int)(KG_C(2.0) * half / step) + 5; /* two more each side */
        KG_P(tg_scan_span)(m12, m13, m23, 0, center - half - KG_C(2.0) * step, step, cells, &starts);
        if (starts.overflow) {
            return 0;
        }
        for (k = 0; k < starts.n; ++k) {
            kg_real c, s;
            KG_P(tg_start_trig)(starts.phi[k], &c, &s);
            KG_P(top_from_root)(set, c, s, m12, m13, m23, 0);
        }
        if (set->overflow) {
            return 0;
        }
        if (KG_P(top_window_nearest)(set, prev6, &need) < 0) {
            rho *= KG_C(4.0); /* nothing here: a wider window */
        } else if (need <= rho) {
            return 1; /* every mode nearer than the nearest found was in this window */
        } else {
            rho = need;
        }
    }
    return 0;
}
#endif
