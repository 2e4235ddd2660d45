/* Forward kinematics of the bottom 3-PRR module: every assembly mode from the real
 * roots of the derived polynomial, each polished and certified (Kantorovich), then the
 * working mode or the one nearest a previous state (the C twin of plain/bottom_fk.py).
 * The including file defines the derived kernels KG_P(k_bottom_poly),
 * KG_P(k_bottom_from_t), KG_P(k_bottom_residual_trig); the root finder
 * KG_P(k_real_roots_cascade) (roots.c, degree POLY_DEGREE); the geometry constants
 * stroke_min, stroke_max, home_pose, LENGTH_UNIT, METRIC_B, BOTTOM_GAMMA, BOTTOM_NOISE,
 * BOTTOM_STEP_CAP, BOTTOM_RADIUS_CAP, POLY_DEGREE; the settings KG_POLISH_STEPS,
 * KG_BOTTOM_TRACK_STEPS, KG_BOTTOM_STEP_DONE, KG_RESIDUAL_TOL, KG_DEDUPE_TOL,
 * KG_SINGULAR_TOL, KG_LEAD_TOL, KG_EPS, PREVIOUS_LENGTH_MAX, PREVIOUS_ANGLE_MAX,
 * POSE_ANGLE_MAX; the scalar math; results.c, linalg3.c, step_trig.c, bottom_ik.c.
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

static int KG_P(check_sliders)(const kg_real d[3], KG_P(fail) *fail)
{
    int i;
    if (!KG_P(finite)(d, 3)) {
        return KG_P(fail_with)(fail, KG_U(BAD_INPUT), 0, KG_U(LIMIT_NONE));
    }
    for (i = 0; i < 3; ++i) {
        if (d[i] < stroke_min[i] || d[i] > stroke_max[i]) {
            return KG_P(fail_with)(fail, KG_U(JOINT_LIMIT), i + 1, KG_U(LIMIT_STROKE));
        }
    }
    return KG_U(OK);
}

/* A candidate's verdict after its polish. */
#define KG_NOT_A_SOLUTION 0 /* residual too large: a spurious root, dropped */
#define KG_CERTIFIED 1      /* a solution within its error bound, the only one near */
#define KG_UNCERTAIN 2      /* residual small but not certified: ill-conditioned here */

/* Newton steps on the three loop closures from a candidate (NumPy: _polish_bottom):
 * cand = (p_x, p_y, phi, cos phi, sin phi), the trig carried along by step_trig so no
 * residual needs sin or cos. The verdict is a Kantorovich test on the last step, in
 * the variables x = (p_x, p_y, B phi): with J, F at the iterate before it, beta =
 * ||J^-1||, eta = ||step|| + beta * (F's rounding error), and gamma the Lipschitz
 * constant of J, h = beta gamma eta <= 1/4 proves a root within eta of the returned
 * pose and no other within 1 / (beta gamma) of it (and J, so det A, keeps its sign
 * between). cert receives eta and beta gamma [1/mm] (the tracking fast path takes its
 * own radius from them). Float needs no other tolerance than its eps.
 * In float the run stops early once converged: every residual within its rounding
 * bound (eps BOTTOM_NOISE), or a step below KG_BOTTOM_STEP_DONE with every residual
 * within the tolerance (the next step would move the pose by ~beta gamma step^2 / 2).
 * The verdict is then taken at that step, as at the last of `steps` (issue 14: a
 * converged float run took all 6 or 8 steps, ~250 instructions each on the M4F). The
 * double build runs NumPy's fixed steps, its twin step for step. */
static int KG_P(polish_bottom)(const kg_real d[3], kg_real cand[5], int steps, kg_real cert[2])
{
    kg_real F[3], J[9], step[3], pose_cs[4];
    kg_real beta, eta, smax = (kg_real)INFINITY;
    const kg_real residual_tol = KG_RESIDUAL_TOL * LENGTH_UNIT * LENGTH_UNIT;
    int it, i;
#ifdef KG_USE_FLOAT
    int small, noise;
#endif
    for (it = 0; it < steps; ++it) {
        pose_cs[0] = cand[0];
        pose_cs[1] = cand[1];
        pose_cs[2] = cand[3];
        pose_cs[3] = cand[4];
        KG_P(k_bottom_residual_trig)(d, pose_cs, F, J);
        if (!KG_P(solve3)(J, F, step)) {
            return KG_NOT_A_SOLUTION;
        }
        cand[0] -= step[0];
        cand[1] -= step[1];
        KG_P(step_trig)(&cand[2], step[2], &cand[3], &cand[4]);
#ifdef KG_USE_FLOAT
        /* Converged (float only; the double build runs NumPy's fixed steps): F within
         * its own rounding bound (further steps are noise: in float they oscillate at
         * beta eps BOTTOM_NOISE, ~2e-4 mm), or a tiny step with F within the tolerance. */
        noise = 1;
        small = KG_FABS(step[0]) <= KG_BOTTOM_STEP_DONE * LENGTH_UNIT &&
                KG_FABS(step[1]) <= KG_BOTTOM_STEP_DONE * LENGTH_UNIT &&
                METRIC_B * KG_FABS(step[2]) <= KG_BOTTOM_STEP_DONE * LENGTH_UNIT;
        for (i = 0; i < 3; ++i) {
            noise = noise && KG_FABS(F[i]) <= KG_EPS * BOTTOM_NOISE;
            small = small && KG_FABS(F[i]) <= residual_tol;
        }
        if (noise || small) {
            break;
        }
#endif
    }
    cand[2] = KG_P(wrap)(cand[2]);
    for (i = 0; i < 3; ++i) {
        if (!(KG_FABS(F[i]) <= residual_tol)) {
            return KG_NOT_A_SOLUTION;
        }
    }
    for (i = 0; i < 3; ++i) { /* J in x = (p_x, p_y, B phi): its third column / B */
        J[3 * i + 2] /= METRIC_B;
    }
    step[2] *= METRIC_B;
    smax = KG_FABS(step[0]);
    smax = KG_FABS(step[1]) > smax ? KG_FABS(step[1]) : smax;
    smax = KG_FABS(step[2]) > smax ? KG_FABS(step[2]) : smax;
    beta = KG_P(inv_norm3)(J);
    eta = smax + beta * KG_EPS * BOTTOM_NOISE;
    cert[0] = eta;
    cert[1] = beta * BOTTOM_GAMMA;
    if (eta <= BOTTOM_STEP_CAP && beta * BOTTOM_GAMMA * eta <= KG_C(0.25)) {
        return KG_CERTIFIED;
    }
    return KG_UNCERTAIN;
}

/* The tracking fast path's test (NumPy: bottom_fk's `near`): the tracked solution x*
 * is provably the one nearest ref. Kantorovich (Ortega and Rheinboldt 12.6.2, inf-norm
 * in x = (p_x, p_y, B phi), gamma within BOTTOM_RADIUS_CAP of x0 where |F(x0)| is
 * small): h = beta gamma eta <= 1/2 puts x* within t* = (1 - sqrt(1 - 2h)) / (beta gamma)
 * <= 2 eta of x0 (the iterate before the last step), so within eta of the answer x1,
 * and no other solution within t** = (1 + sqrt(1 - 2h)) / (beta gamma) of x0 (R =
 * min(t**, cap)). Another solution y is then >= R - t* from x* (inf-norm, so also in
 * the metric's 2-norm, whose balls of radius < pi B see the wrapped phi as unwrapped),
 * and |x* - ref| <= dist + sqrt(3) eta (dist: the answer's distance from ref, 2-norm):
 * 2 dist + (2 sqrt(3) + 2) eta < R leaves y farther from ref than x*; 6 eta is used.
 * (Until issue 14 this took h <= 1/4 and R = min(1 / (beta gamma), cap): the same proof
 * with R up to half as large; the fast path declined on 14 % of the target sample's
 * tracking rows, each then paying the global solve.) */
static int KG_P(bottom_nearest_proved)(kg_real dist, const kg_real cert[2])
{
    const kg_real eta = cert[0], bg = cert[1], h = bg * eta;
    kg_real radius;
    if (!(h <= KG_C(0.5)) || !(eta <= BOTTOM_STEP_CAP) || !(bg > KG_C(0.0))) {
        return 0;
    }
    radius = (KG_C(1.0) + KG_SQRT(KG_C(1.0) - KG_C(2.0) * h)) / bg;
    radius = radius < BOTTOM_RADIUS_CAP ? radius : BOTTOM_RADIUS_CAP;
    return KG_C(2.0) * dist + KG_C(6.0) * eta < radius;
}

/* The bottom FK's candidates: every polished root with its verdict. One slot more
 * than the polynomial has roots, for the Newton run from a previous state. */
#define KG_BOTTOM_SLOTS (KG_U(BOTTOM_MODES) + 1)
typedef struct KG_P(bottom_set) {
    kg_real pose[KG_BOTTOM_SLOTS][5]; /* p_x, p_y, phi, cos phi, sin phi */
    int verdict[KG_BOTTOM_SLOTS];     /* KG_CERTIFIED or KG_UNCERTAIN */
    int n, n_uncertain;
} KG_P(bottom_set);

/* Keep a polished candidate unless it is no solution or one already held. */
static void KG_P(bottom_keep)(const kg_real start[5], int verdict, KG_P(bottom_set) *set)
{
    int j;
    if (verdict == KG_NOT_A_SOLUTION || !KG_P(finite)(start, 5) || set->n >= KG_BOTTOM_SLOTS) {
        return;
    }
    for (j = 0; j < set->n; ++j) {
        if (KG_FABS(start[0] - set->pose[j][0]) < KG_DEDUPE_TOL * LENGTH_UNIT &&
            KG_FABS(start[1] - set->pose[j][1]) < KG_DEDUPE_TOL * LENGTH_UNIT &&
            KG_FABS(KG_P(wrap)(start[2] - set->pose[j][2])) < KG_DEDUPE_TOL) {
            if (verdict == KG_CERTIFIED && set->verdict[j] != KG_CERTIFIED) {
                KG_P(copy)(set->pose[j], start, 5); /* two roots polished onto one pose */
                set->verdict[j] = KG_CERTIFIED;
                set->n_uncertain -= 1;
            }
            return;
        }
    }
    KG_P(copy)(set->pose[set->n], start, 5);
    set->verdict[set->n] = verdict;
    set->n_uncertain += verdict == KG_UNCERTAIN;
    set->n += 1;
}

/* Polish a start pose and keep it (bottom_keep). */
static void KG_P(bottom_add)(const kg_real d[3], kg_real start[5], int steps,
                               KG_P(bottom_set) *set)
{
    kg_real cert[2];
    const int verdict = KG_P(polish_bottom)(d, start, steps, cert);
    KG_P(bottom_keep)(start, verdict, set);
}

/* Candidate poses of sliders d: real roots t of the polynomial (and phi = pi when the
 * leading coefficient vanishes), p from t, Newton polish, verdict, dedupe. */
static int KG_P(bottom_candidates)(const kg_real d[3], KG_P(bottom_set) *set,
                                     KG_P(fail) *fail)
{
    kg_real coeffs[POLY_DEGREE + 1], content[1], roots[POLY_DEGREE];
    kg_real scale = KG_C(0.0), dmax = KG_C(0.0);
    int status, n_roots = 0, k, i;
    set->n = 0;
    set->n_uncertain = 0;
    status = KG_P(check_sliders)(d, fail);
    if (status != KG_U(OK)) {
        return status;
    }
    KG_P(k_bottom_poly)(d, coeffs, content);
    for (i = 0; i < 3; ++i) {
        dmax = KG_FABS(d[i]) > dmax ? KG_FABS(d[i]) : dmax;
    }
    if (KG_FABS(content[0]) <= KG_SINGULAR_TOL * (KG_C(1.0) + dmax) * (KG_C(1.0) + dmax)) {
        return KG_P(fail_with)(fail, KG_U(SINGULAR), 0, KG_U(LIMIT_NONE));
    }
    for (i = 0; i <= POLY_DEGREE; ++i) {
        scale = KG_FABS(coeffs[i]) > scale ? KG_FABS(coeffs[i]) : scale;
    }
    /* Real roots (and near-double ones) by the derivative cascade, which keeps the
     * count right in float (a Sturm chain, tried first, lost it). Roots the finder could not
     * certify (status != OK) are still candidates: the polish's verdict decides. */
    (void)KG_P(k_real_roots_cascade)(coeffs, roots, &n_roots);
    for (k = 0; k <= n_roots; ++k) {
        kg_real pose[5];
        if (k < n_roots) {
            /* cos/sin(phi) rational in t = tan(phi/2); phi itself only for the output. */
            const kg_real t = roots[k], w = KG_C(1.0) / (KG_C(1.0) + t * t);
            kg_real tt[1], num[2], den[1];
            tt[0] = t;
            KG_P(k_bottom_from_t)(d, tt, num, den);
            if (den[0] == KG_C(0.0)) {
                continue;
            }
            pose[0] = num[0] / den[0];
            pose[1] = num[1] / den[0];
            pose[2] = KG_C(2.0) * KG_ATAN(t);
            pose[3] = (KG_C(1.0) - t * t) * w;
            pose[4] = KG_C(2.0) * t * w;
        } else {
            /* A vanishing leading coefficient is a root at t = inf (phi = pi); p there
             * comes from Newton on the loop closures (NumPy: the last slot). */
            if (!(KG_FABS(coeffs[0]) <= KG_LEAD_TOL * scale) || !(scale > KG_C(0.0))) {
                break;
            }
            pose[0] = KG_C(0.0);
            pose[1] = KG_C(0.0);
            pose[2] = KG_PI;
            pose[3] = KG_C(-1.0);
            pose[4] = KG_C(0.0);
        }
        if (KG_P(finite)(pose, 5)) {
            KG_P(bottom_add)(d, pose, KG_POLISH_STEPS, set);
        }
    }
    return KG_U(OK);
}

/* No certified candidate: SINGULAR where some real root could not be certified (the
 * pose may exist, but this precision cannot resolve it), else UNREACHABLE. */
static int KG_P(bottom_none)(const KG_P(bottom_set) *set, KG_P(fail) *fail)
{
    const int status = set->n_uncertain > 0 ? KG_U(SINGULAR) : KG_U(UNREACHABLE);
    return KG_P(fail_with)(fail, status, 0, KG_U(LIMIT_NONE));
}

int KG_P(bottom_fk_all)(const kg_real d[3], kg_real poses[KG_U(BOTTOM_MODES)][3],
                         int *n_modes, KG_P(fail) *fail)
{
    KG_P(bottom_set) set;
    int i, n = 0;
    const int status = KG_P(bottom_candidates)(d, &set, fail);
    if (status != KG_U(OK)) {
        return status;
    }
    if (set.n_uncertain > 0 || set.n == 0) { /* a mode it cannot certify: no list */
        return KG_P(bottom_none)(&set, fail);
    }
    for (i = 0; i < set.n && i < KG_U(BOTTOM_MODES); ++i) {
        KG_P(copy)(poses[n++], set.pose[i], 3);
    }
    *n_modes = n;
    return KG_P(fail_with)(fail, KG_U(OK), 0, KG_U(LIMIT_NONE));
}

/* A previous state is finite and within PREVIOUS_*_MAX (lengths where length[i]). */
static int KG_P(previous_ok)(const kg_real prev[3], const int length[3])
{
    int i;
    for (i = 0; i < 3; ++i) {
        const kg_real bound = length[i] ? PREVIOUS_LENGTH_MAX : PREVIOUS_ANGLE_MAX;
        if (!(KG_FABS(prev[i]) <= bound)) { /* NaN fails too */
            return 0;
        }
    }
    return 1;
}

/* |dp|^2 + (|b| dphi)^2, angles wrapped. */
static kg_real KG_P(bottom_distance)(const kg_real a[3], const kg_real b[3])
{
    const kg_real dx = a[0] - b[0], dy = a[1] - b[1];
    const kg_real dphi = METRIC_B * KG_P(wrap)(a[2] - b[2]);
    return dx * dx + dy * dy + dphi * dphi;
}

/* The candidate nearest ref, among those in the working mode if mode_only. A previous
 * state (not mode_only) also starts a Newton run of its own, so the mode it tracks is
 * found even where the polynomial's roots are rough (float near a singularity). An
 * uncertain candidate that would have been chosen makes the answer SINGULAR: a mode
 * choice the scalar type cannot resolve is reported, not guessed. */
static int KG_P(bottom_pick)(const kg_real d[3], const kg_real ref[3], int mode_only,
                               kg_real pose[3], KG_P(fail) *fail)
{
    KG_P(bottom_set) set;
    kg_real best_score = KG_C(0.0), uncertain_score = (kg_real)INFINITY;
    kg_real tracked[5], cert[2];
    int i, best = -1, status, tracked_verdict = KG_NOT_A_SOLUTION;
    if (!mode_only) {
        status = KG_P(check_sliders)(d, fail);
        if (status != KG_U(OK)) {
            return status;
        }
        static const int lengths[3] = {1, 1, 0};
        if (!KG_P(previous_ok)(ref, lengths)) {
            return KG_P(fail_with)(fail, KG_U(BAD_INPUT), 0, KG_U(LIMIT_NONE));
        }
        tracked[0] = ref[0];
        tracked[1] = ref[1];
        /* previous's phi may be up to PREVIOUS_ANGLE_MAX (1e4 rad): beyond POSE_ANGLE_MAX
         * Newton starts from it wrapped (libm's exact reduction of a larger angle costs
         * ~4,000 instructions per sin/cos on a Cortex-M4F; the distances wrap anyway). */
        tracked[2] = KG_FABS(ref[2]) > POSE_ANGLE_MAX ? KG_P(wrap)(ref[2]) : ref[2];
        tracked[3] = KG_COS(tracked[2]);
        tracked[4] = KG_SIN(tracked[2]);
        tracked_verdict = KG_P(polish_bottom)(d, tracked, KG_BOTTOM_TRACK_STEPS, cert);
        /* Fast path, provably the global answer (bottom_nearest_proved). */
        if (tracked_verdict != KG_NOT_A_SOLUTION && KG_P(finite)(tracked, 5) &&
            KG_P(bottom_nearest_proved)(KG_SQRT(KG_P(bottom_distance)(tracked, ref)), cert)) {
            KG_P(copy)(pose, tracked, 3);
            return KG_P(fail_with)(fail, KG_U(OK), 0, KG_U(LIMIT_NONE));
        }
    }
    status = KG_P(bottom_candidates)(d, &set, fail);
    if (status != KG_U(OK)) {
        return status;
    }
    if (!mode_only) {
        KG_P(bottom_keep)(tracked, tracked_verdict, &set);
    }
    for (i = 0; i < set.n; ++i) {
        kg_real score;
        if (mode_only && !KG_P(candidate_in_mode)(d, set.pose[i])) {
            continue;
        }
        score = KG_P(bottom_distance)(set.pose[i], ref);
        if (set.verdict[i] != KG_CERTIFIED) {
            uncertain_score = score < uncertain_score ? score : uncertain_score;
        } else if (best < 0 || score < best_score) {
            best = i;
            best_score = score;
        }
    }
    if (uncertain_score < (kg_real)INFINITY && (best < 0 || uncertain_score <= best_score)) {
        return KG_P(fail_with)(fail, KG_U(SINGULAR), 0, KG_U(LIMIT_NONE));
    }
    if (best < 0) {
        if (set.n == 0) {
            return KG_P(bottom_none)(&set, fail);
        }
        return KG_P(fail_with)(fail, KG_U(WRONG_MODE), 0, KG_U(LIMIT_NONE));
    }
    KG_P(copy)(pose, set.pose[best], 3);
    return KG_P(fail_with)(fail, KG_U(OK), 0, KG_U(LIMIT_NONE));
}

int KG_P(bottom_fk)(const kg_real d[3], kg_real pose[3], KG_P(fail) *fail)
{
    return KG_P(bottom_pick)(d, home_pose, 1, pose, fail);
}

int KG_P(bottom_fk_nearest)(const kg_real d[3], const kg_real previous[3], kg_real pose[3],
                             KG_P(fail) *fail)
{
    return KG_P(bottom_pick)(d, previous, 0, pose, fail);
}
