/* The top FK's choice: tracking first (top_tracking.c), else every mode (top_modes.c)
 * and the working one or the one nearest the previous state, then its limits; the
 * public top_fk6, top_fk_nearest, top_fk (the C twin of plain/top_fk.py's top_fk6).
 * The including file defines KG_NOINLINE; the scalar math; results.c, bottom_fk.c
 * (previous_ok), top_newton.c, top_modes.c, top_tracking.c and (float) top_window.c.
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

/* Whether mode j of the set has no other root within KG_TOP_ISOLATION rad (float only:
 * the macro is 0 in double, which resolves modes 1e-9 rad apart). The float scan and
 * polish resolve modes to about 1e-4 rad: two closer than ~1e-3 rad (near a type-II
 * singularity or an S-joint cone edge, where two assembly modes meet) are merged or one
 * is missed, and choosing between them guesses. Measured before this test, against the
 * double build: 34 of 15,000 whole-workspace fk_nearest answers (previous one 500 mm/s
 * tick away) were the twin, up to 0.35 mm and 0.13 rad off; after it, none.
 * The bound: for roots x* and y of D, 0 = D(y) - D(x*) = J(x*) (y - x*) + r with
 * |r| <= gamma |y - x*|^2 / 2 (gamma: top_gamma), so |y - x*| >= 2 / (beta* gamma),
 * beta* = |J(x*)^-1|. At the mode's iterate x, |x - x*| ~ delta (the next Newton step)
 * and beta* <= beta / (1 - beta gamma delta) (Banach), so any other root lies
 * >= 2 (1 - beta gamma delta) / (beta gamma) away. delta is the computed step, not a
 * rounding bound: with D's bound (top_tracked's eta) the test refused 7 % of uniform
 * rows in float, with the step 0.3-0.9 % (docs/top_fk.md). */
static int KG_P(top_isolated)(const KG_P(top_set) *set, int j)
{
    kg_real D[3], J[9], det[1], step[3], m12[9], m13[9], m23[9];
    kg_real bg, delta = KG_C(0.0);
    int i;
    KG_P(k_top_constraints_trig)(set->cos1, set->sin1, set->cos2[j], set->sin2[j], D, J, det);
    if (!KG_P(solve3)(J, D, step)) {
        return 0;
    }
    for (i = 0; i < 3; ++i) {
        delta = KG_FABS(step[i]) > delta ? KG_FABS(step[i]) : delta;
    }
    KG_P(k_top_pair_forms)(set->cos1, set->sin1, m12, m13, m23);
    bg = KG_P(inv_norm3)(J) * KG_P(top_gamma)(m12, m13, m23);
    return bg * delta < KG_C(1.0) &&
           KG_C(2.0) * (KG_C(1.0) - bg * delta) >= KG_TOP_ISOLATION * bg;
}

/* The global choice (NumPy: _top_fk6_global): every mode (top_candidates), then
 * previous NULL, the one working mode (WRONG_MODE if none, AMBIGUOUS if two); else the
 * mode nearest prev6 (previous in pose6 form) by the metric. Then its tilt and cone
 * limits. A function of its own so that its mode set (576 bytes in float) and the
 * tracking attempt's terms need not share one stack frame. */
static KG_NOINLINE int KG_P(top_fk6_global)(const kg_real theta1[3], const kg_real previous[3],
                                  const kg_real prev6[6], kg_real pose6[6], KG_P(fail) *fail)
{
    KG_P(top_set) set;
    KG_P(top_terms) limits;
    kg_real out[6], best_score = (kg_real)INFINITY;
    kg_real second_score = (kg_real)INFINITY;
    int j, status, count = 0, chosen = -1, second = -1, doubt = 0;
#ifdef KG_USE_FLOAT
    /* With previous: the modes of a theta_22 window that holds every one nearer previous
     * than the tracked mode (top_window.c), where it can be bounded; doubt as below. */
    const int windowed = previous != 0 && prev6 != 0 &&
                         KG_P(top_window_candidates)(theta1, previous, prev6, &set, &doubt);
#else
    const int windowed = 0;
#endif
    status = windowed ? KG_U(OK) : KG_P(top_candidates)(theta1, &set, fail);
    if (status != KG_U(OK)) {
        return status;
    }
    if (previous != 0 && prev6 == 0) {
        return KG_P(fail_with)(fail, KG_U(BAD_INPUT), 0, KG_U(LIMIT_NONE));
    }
#ifdef KG_USE_FLOAT
    if (previous != 0 && !windowed) {
        /* The float scan can miss a mode lying close to another (docs/top_fk.md); the
         * one previous tracks is then found by Newton from previous's passive angles
         * (as the bottom's Newton run from previous joins its roots). */
        kg_real th2[3], c2[3], s2[3], det, acc, radii[2], s_prev[2];
        if (KG_P(top_seed_of)(previous, theta1, th2, s_prev)) {
            for (j = 0; j < 3; ++j) {
                c2[j] = KG_COS(th2[j]);
                s2[j] = KG_SIN(th2[j]);
            }
            if (KG_P(top_polish)(&set, c2, s2, &det, &acc, radii, 0)) {
                KG_P(top_keep)(&set, c2, s2, det, acc, radii);
            } else {
                /* Newton from previous's own joints came near a root and stalled: two
                 * modes meet there (a near-double root), where the scan misses both
                 * as often (one such row: the chosen mode 0.13 rad from the nearest).
                 * Refused (after the chosen mode's limits, as NumPy orders the
                 * causes) rather than answered from the modes farther away. */
                doubt = KG_P(top_stalled)(&set, c2, s2);
            }
        }
    }
#endif
    for (j = 0; j < set.n; ++j) {
        const int mode = KG_P(top_mode_pose)(&set, j, out, &limits);
        int take;
        if (previous == 0) {
            take = mode && count++ == 0;
        } else {
            const kg_real score = KG_P(top_distance)(out, prev6);
            take = score < best_score;
            if (take) {
                second_score = best_score;
                second = chosen;
                best_score = score;
            } else if (score < second_score) {
                second_score = score;
                second = j;
            }
        }
        if (take) {
            chosen = j;
        }
    }
    if (previous == 0 && count != 1) {
        status = count == 0 ? KG_U(WRONG_MODE) : KG_U(AMBIGUOUS);
        return KG_P(fail_with)(fail, status, 0, KG_U(LIMIT_NONE));
    }
    if (chosen < 0) {
        return KG_P(fail_with)(fail, KG_U(WRONG_MODE), 0, KG_U(LIMIT_NONE));
    }
    /* The chosen mode's pose and limit terms again (one kernel call: no second copy of
     * them kept through the loop). */
    (void)KG_P(top_mode_pose)(&set, chosen, out, &limits);
    if (!KG_P(finite)(out, 6)) {
        return KG_P(fail_with)(fail, KG_U(WRONG_MODE), 0, KG_U(LIMIT_NONE));
    }
    status = KG_P(top_limits)(&limits, fail);
    if (status != KG_U(OK)) {
        return status;
    }
    /* With previous only: without one, rule 4 takes the working mode, and a twin merged
     * into it lies within the twins' separation (0.023 mm, 1.6e-3 rad at most measured;
     * the twin test refused 3 % of fk(ik(x)) rows there). */
    if (doubt || (previous != 0 && KG_TOP_ISOLATION > KG_C(0.0) &&
                  !KG_P(top_isolated)(&set, chosen))) {
        return KG_P(fail_with)(fail, KG_U(SINGULAR), 0, KG_U(LIMIT_NONE));
    }
#ifdef KG_USE_FLOAT
    /* Two modes as near previous as float can tell (their distances within the sum of
     * their pose errors, TOP_POSE_PER_RAD l_2,max x each mode's accuracy (at least eps,
     * a polish may report 0): one such row
     * took the mode 0.2 mm from NumPy's, the squared distances 0.1826 and 0.1815):
     * AMBIGUOUS. Double's errors (~1e-11 mm) leave no such ties in practice. */
    if (previous != 0 && second >= 0 &&
        KG_SQRT(second_score) - KG_SQRT(best_score) <=
            TOP_POSE_PER_RAD * L_2_MAX *
                (set.accuracy[chosen] + set.accuracy[second] + KG_C(2.0) * KG_EPS)) {
        return KG_P(fail_with)(fail, KG_U(AMBIGUOUS), 0, KG_U(LIMIT_NONE));
    }
#else
    (void)second;
#endif
    KG_P(copy)(pose6, out, 6);
    return KG_P(fail_with)(fail, KG_U(OK), 0, KG_U(LIMIT_NONE));
}

/* Choose among all modes (NumPy: top_fk6): previous NULL, the one working mode
 * (WRONG_MODE if none, AMBIGUOUS if two); else the mode nearest previous by the metric,
 * first from the tracking fast path where its certificate holds. Then the chosen
 * mode's tilt and cone limits. */
int KG_P(top_fk6)(const kg_real theta1[3], const kg_real previous[3], kg_real pose6[6],
                   KG_P(fail) *fail)
{
    kg_real prev6[6];
    static const int lengths[3] = {1, 0, 0};
    const int prev_ok = previous != 0 && KG_P(previous_ok)(previous, lengths);
    if (prev_ok) {
        KG_P(top_pose6_principal)(previous, prev6);
    }
    if (prev_ok && KG_P(check_top_inputs)(theta1, 0, 0) == KG_U(OK)) {
        kg_real best[6];
        KG_P(top_terms) best_limits;
        if (KG_P(top_tracked)(theta1, previous, prev6, best, &best_limits)) {
            const int status = KG_P(top_limits)(&best_limits, fail);
            if (status != KG_U(OK)) {
                return status;
            }
            KG_P(copy)(pose6, best, 6);
            return KG_P(fail_with)(fail, KG_U(OK), 0, KG_U(LIMIT_NONE));
        }
    }
    return KG_P(top_fk6_global)(theta1, previous, prev_ok ? prev6 : 0, pose6, fail);
}

int KG_P(top_fk_nearest)(const kg_real theta1[3], const kg_real previous[3], kg_real pose[3],
                          KG_P(fail) *fail)
{
    kg_real pose6[6];
    const int status = KG_P(top_fk6)(theta1, previous, pose6, fail);
    if (status == KG_U(OK)) {
        KG_P(copy)(pose, pose6 + 2, 3);
    }
    return status;
}

int KG_P(top_fk)(const kg_real theta1[3], kg_real pose[3], KG_P(fail) *fail)
{
    return KG_P(top_fk_nearest)(theta1, 0, pose, fail);
}
