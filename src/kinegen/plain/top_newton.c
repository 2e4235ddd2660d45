/* Local forward kinematics of the top module: Newton on Eq. 25 from a seed (given, the
 * second-order estimate about home, or a continuation from home), and the working-mode
 * test of its result (the C twin of plain/top_newton.py and top_terms.py).
 * The including file defines the derived kernels KG_P(k_top_constraints_trig),
 * KG_P(k_top_ik_terms), KG_P(k_top_level_seed), KG_P(k_top_fk_terms); the geometry
 * constants home_pose, home_theta1, home_theta2, home_top_jacobian, home_top_hessian,
 * THETA_MIN, THETA_MAX, COS_TILT_LIMIT, HOME_DET_TOP_SIGN; the settings KG_NEWTON_*,
 * KG_DET_REUSE_TOL, KG_SINGULAR_TOL, SEED_ANGLE_MAX, CONTINUATION_STEPS and the header's
 * KG_U(NEWTON_MAX_ITER), KG_U(NEWTON_SEEDED_MAX_ITER); the scalar math; results.c,
 * linalg3.c, step_trig.c, top_ik.c.
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

/* What a Newton run leaves for the working-mode test: the joints' cos/sin at its last
 * iterate (the kernels downstream take them instead of the angles) and the det of
 * dD/dtheta_i2 (rule 4). */
typedef struct KG_P(solved) {
    kg_real cos1[3], sin1[3], cos2[3], sin2[3];
    kg_real det;
} KG_P(solved);

/* Newton on Eq. 25 (NumPy: _newton_top): converged once the step just taken predicts
 * a next step below the tolerance, |s_k|^2 / |s_k-1| <= tol (|s_0| := tol), and the
 * previous step was already below KG_NEWTON_NEAR (so the iteration is contracting near
 * a root, where the ratio test holds: far from one a huge step would vouch for any). */
static int KG_P(newton_top)(const kg_real theta1[3], kg_real theta2[3], int *iterations,
                              KG_P(solved) *sv, int trig2_given, int max_iter)
{
    kg_real D[3], J[9], det[1], step[3];
    kg_real *cos1 = sv->cos1, *sin1 = sv->sin1, *cos2 = sv->cos2, *sin2 = sv->sin2;
    kg_real last = KG_NEWTON_STEP_TOL;
    int it, i;
    for (i = 0; i < 3; ++i) { /* theta1 is fixed: its trig once, not per iteration */
        cos1[i] = KG_COS(theta1[i]);
        sin1[i] = KG_SIN(theta1[i]);
        if (!trig2_given) { /* else sv holds cos/sin(theta2) already (estimate_seed) */
            cos2[i] = KG_COS(theta2[i]);
            sin2[i] = KG_SIN(theta2[i]);
        }
    }
    for (it = 1; it <= max_iter; ++it) {
        kg_real jmax = KG_C(0.0), smax = KG_C(0.0);
        *iterations = it;
        KG_P(k_top_constraints_trig)(cos1, sin1, cos2, sin2, D, J, det);
        sv->det = det[0];
        for (i = 0; i < 9; ++i) {
            jmax = KG_FABS(J[i]) > jmax ? KG_FABS(J[i]) : jmax;
        }
        if (KG_FABS(det[0]) <= KG_SINGULAR_TOL * jmax * jmax * jmax) {
            return KG_U(SINGULAR);
        }
        if (!KG_P(solve3)(J, D, step)) {
            /* A NaN/Inf system: NumPy iterates NaN to the cap; the iterate is lost. */
            theta2[0] = theta2[1] = theta2[2] = (kg_real)NAN;
            return KG_U(NO_CONVERGENCE);
        }
        for (i = 0; i < 3; ++i) {
            KG_P(step_trig)(&theta2[i], step[i], &cos2[i], &sin2[i]);
            smax = KG_FABS(step[i]) > smax ? KG_FABS(step[i]) : smax;
        }
        if (last <= KG_NEWTON_NEAR && smax * smax <= KG_NEWTON_STEP_TOL * last) {
            if (KG_FABS(det[0]) <= KG_DET_REUSE_TOL * jmax * jmax * jmax) {
                /* det was taken one step (smax) back: near zero, its sign at the
                 * solution (rule 4) needs a fresh evaluation. */
                KG_P(k_top_constraints_trig)(cos1, sin1, cos2, sin2, D, J, det);
                sv->det = det[0];
            }
            return KG_U(OK);
        }
        last = smax;
    }
    return KG_U(NO_CONVERGENCE);
}

/* Passive angles seeding Newton when no previous state is given (NumPy: estimate_seed):
 * the pose to second order from home, pose_m ~ home_m + (J_mk + H_mkl dtheta_l / 2)
 * dtheta_k, through the closed-form IK; where that is out of reach, the level platform
 * cos(theta_i2) of top_level_seed. cos2, sin2 receive
 * cos/sin(seed) from the same terms, so Newton's first iteration needs no sincos. */
static void KG_P(estimate_seed)(const kg_real theta1[3], kg_real seed[3], kg_real cos2[3],
                                  kg_real sin2[3])
{
    kg_real delta[3], guess[3], k1[3], k2[3], elev[3], ce[3], se[3], level[3];
    int i, j, l, ok = 1;
    for (i = 0; i < 3; ++i) {
        delta[i] = theta1[i] - home_theta1[i];
    }
    for (i = 0; i < 3; ++i) {
        kg_real s = KG_C(0.0);
        for (j = 0; j < 3; ++j) {
            kg_real row = home_top_jacobian[3 * i + j];
            for (l = 0; l < 3; ++l) {
                row += KG_C(0.5) * home_top_hessian[9 * i + 3 * j + l] * delta[l];
            }
            s += row * delta[j];
        }
        guess[i] = home_pose[3 + i] + s;
    }
    KG_P(k_top_ik_terms)(guess, k1, k2, elev, ce, se);
    for (i = 0; i < 3; ++i) {
        ok = ok && KG_FABS(k1[i]) <= KG_C(1.0) && KG_FABS(k2[i]) <= KG_C(1.0);
    }
    if (!ok) {
        KG_P(k_top_level_seed)(theta1, level);
    }
    for (i = 0; i < 3; ++i) {
        if (ok) {
            /* seed = -(acos(k) + elev); its cos/sin by the angle sum, no trig. */
            const kg_real k = KG_P(clip1)(k2[i]), sk = KG_SQRT(KG_C(1.0) - k * k);
            seed[i] = -KG_ACOS(k) - elev[i];
            cos2[i] = k * ce[i] - sk * se[i];
            sin2[i] = -(sk * ce[i] + k * se[i]);
        } else {
            const kg_real c2 = KG_P(clip1)(level[i]);
            seed[i] = -KG_ACOS(c2);
            cos2[i] = c2;
            sin2[i] = -KG_SQRT(KG_C(1.0) - c2 * c2);
        }
    }
}

/* docs/conventions.md's top rules 1-4 for solved joint angles; pose6 receives their pose and
 * limits the tilt and S-joint-cone terms (cos_tilt, link_c) the limit check needs. */
typedef struct KG_P(top_terms) {
    kg_real cos_tilt[1];
    kg_real link_c[9];
} KG_P(top_terms);

static int KG_P(top_in_mode)(const KG_P(solved) *sv, kg_real pose6[6],
                               KG_P(top_terms) *limits)
{
    kg_real knee[3], s_above[3], det[1], cos_sum[1];
    int i, mode;
    /* One kernel for the pose and the mode/limit terms: R_bc comes from the joint
     * triangle, not from sin/cos of the recovered psi. */
    KG_P(k_top_fk_terms)(sv->cos1, sv->sin1, sv->cos2, sv->sin2, pose6, knee, s_above,
                           limits->cos_tilt, limits->link_c, cos_sum);
#ifdef KG_USE_FLOAT
    {
        /* Float rounding moves det by more than a step can: evaluate it at the solution. */
        kg_real D[3], J[9];
        KG_P(k_top_constraints_trig)(sv->cos1, sv->sin1, sv->cos2, sv->sin2, D, J, det);
    }
#else
    /* Rule 4 needs only the sign of det at the converged theta2. Newton's last Jacobian
     * is one step back (below 1e-6 rad); where |det| is small enough for a zero
     * crossing within it, _newton_top evaluated det again at the solution. */
    det[0] = sv->det;
#endif
    mode = pose6[2] > KG_C(0.0) && KG_FABS(pose6[5]) < KG_C(0.5) * KG_PI && cos_sum[0] > KG_C(0.0) &&
           det[0] * HOME_DET_TOP_SIGN > KG_C(0.0);
    for (i = 0; i < 3; ++i) {
        mode = mode && knee[i] > KG_C(0.0) && s_above[i] > KG_C(0.0);
    }
    return mode;
}

/* The tilt and cone limits from precomputed terms (as check_top_limits). */
static int KG_P(top_limits)(const KG_P(top_terms) *t, KG_P(fail) *fail)
{
    if (t->cos_tilt[0] < COS_TILT_LIMIT) {
        return KG_P(fail_with)(fail, KG_U(JOINT_LIMIT), 0, KG_U(LIMIT_TILT));
    }
    return KG_P(check_cones)(t->link_c, fail);
}

/* Newton along theta_1(s) = home + s (theta_1 - home), s = 1/K .. 1, from the home
 * passive angles (NumPy: _continuation): the fallback when the seed lands elsewhere. */
static void KG_P(continuation)(const kg_real theta1[3], kg_real theta2[3], int *iterations)
{
    int k, i, it = 0;
    KG_P(copy)(theta2, home_theta2, 3);
    for (k = 1; k <= CONTINUATION_STEPS; ++k) {
        const kg_real s = (kg_real)k / (kg_real)CONTINUATION_STEPS;
        kg_real th1[3];
        for (i = 0; i < 3; ++i) {
            th1[i] = home_theta1[i] + s * (theta1[i] - home_theta1[i]);
        }
        KG_P(solved) unused;
        (void)KG_P(newton_top)(th1, theta2, &it, &unused, 0, KG_U(NEWTON_MAX_ITER));
        *iterations += it;
    }
}

static int KG_P(check_top_inputs)(const kg_real theta1[3], const kg_real seed[3],
                                    KG_P(fail) *fail)
{
    int i;
    if (!KG_P(finite)(theta1, 3)) {
        return KG_P(fail_with)(fail, KG_U(BAD_INPUT), 0, KG_U(LIMIT_NONE));
    }
    for (i = 0; i < 3; ++i) {
        if (theta1[i] < THETA_MIN || theta1[i] > THETA_MAX) {
            return KG_P(fail_with)(fail, KG_U(JOINT_LIMIT), i + 1, KG_U(LIMIT_ACTIVE_ANGLE));
        }
    }
    for (i = 0; seed != 0 && i < 3; ++i) {
        if (!(KG_FABS(seed[i]) <= SEED_ANGLE_MAX)) { /* NaN fails too */
            return KG_P(fail_with)(fail, KG_U(BAD_INPUT), 0, KG_U(LIMIT_NONE));
        }
    }
    return KG_U(OK);
}

/* Newton from seed, or from the estimate with the continuation fallback (NumPy:
 * top_fk_joints after its input checks). Returns the Newton status; *mode is 1 or 0
 * when the working mode of the returned theta2 was evaluated on the way (pose6 and
 * limits filled), -1 when not. */
static int KG_P(top_joints)(const kg_real theta1[3], const kg_real seed[3], kg_real th2[3],
                              int *iterations, int *mode, kg_real pose6[6],
                              KG_P(top_terms) *limits, KG_P(solved) *sv)
{
    int status, it = 0;
    *mode = -1;
    *iterations = 0;
    if (seed != 0) {
        KG_P(copy)(th2, seed, 3);
        return KG_P(newton_top)(theta1, th2, iterations, sv, 0, KG_U(NEWTON_SEEDED_MAX_ITER));
    }
    KG_P(estimate_seed)(theta1, th2, sv->cos2, sv->sin2);
    status = KG_P(newton_top)(theta1, th2, iterations, sv, 1, KG_U(NEWTON_MAX_ITER));
    if (status == KG_U(OK)) {
        *mode = KG_P(top_in_mode)(sv, pose6, limits);
        if (*mode) {
            return status;
        }
    }
    /* The estimate led Newton out of the working mode: continue from home, then a last
     * Newton run from the continuation's end decides. Its result is the answer (NumPy
     * keeps the continuation's end instead, which is not a solution when the last
     * stage wandered; reported to the template's owner). */
    *mode = -1;
    KG_P(continuation)(theta1, th2, iterations);
    status = KG_P(newton_top)(theta1, th2, &it, sv, 0, KG_U(NEWTON_MAX_ITER));
    *iterations += it;
    return status;
}

int KG_P(top_fk_joints)(const kg_real theta1[3], const kg_real seed[3], kg_real theta2[3],
                         int *iterations, KG_P(fail) *fail)
{
    kg_real th2[3], pose6[6];
    KG_P(top_terms) limits;
    KG_P(solved) sv;
    int status, iters = 0, mode;
    if (iterations != 0) {
        *iterations = 0;
    }
    status = KG_P(check_top_inputs)(theta1, seed, fail);
    if (status != KG_U(OK)) {
        return status;
    }
    status = KG_P(top_joints)(theta1, seed, th2, &iters, &mode, pose6, &limits, &sv);
    if (iterations != 0) {
        *iterations = iters;
    }
    if (status != KG_U(OK)) {
        return KG_P(fail_with)(fail, status, 0, KG_U(LIMIT_NONE));
    }
    KG_P(copy)(theta2, th2, 3);
    return KG_P(fail_with)(fail, KG_U(OK), 0, KG_U(LIMIT_NONE));
}
