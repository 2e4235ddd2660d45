/* The top FK's tracking fast path: Newton from the previous state's joints, accepted only
 * where a Kantorovich certificate proves the one solution near it is the previous
 * mode's (the C twin of plain/top_tracking.py; the metric of top_terms.py).
 * The including file defines the derived kernels KG_P(k_top_parasitic), KG_P(k_top_parasitic_q),
 * KG_P(k_top_constraints_trig), KG_P(k_top_pair_forms), KG_P(k_top_fk_terms); the
 * geometry constants METRIC_R_C, L_2_MIN, L_2_MAX, TOP_NOISE, TOP_POSE_PER_RAD; the
 * settings KG_TRACK_STEPS, KG_TRACK_TOL, KG_EPS; KG_NOINLINE; the scalar math;
 * results.c, linalg3.c, step_trig.c, top_ik.c, top_newton.c.
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

/* (q_x, q_y, q_z, psi_x, psi_y, psi_z) of a top pose with psi_z on the principal branch
 * |psi_z| <= pi/2 of Eq. 15 (NumPy: top_pose6_principal): a previous state in the form
 * the modes are compared in. psi_z solves A cos psi_z + B sin psi_z = 0 (per leg);
 * k_top_parasitic gives the root atan2(-A, B), the other root psi_z -+ pi is the
 * principal one where that lies beyond pi/2 (then q_x, q_y of it). The symmetric
 * design's tan psi_z = -s_x s_y / (c_x + c_y) does not hold for per-leg geometry. */
static void KG_P(top_pose6_principal)(const kg_real pose[3], kg_real pose6[6])
{
    kg_real par[3], yaw[1];
    KG_P(k_top_parasitic)(pose, par);
    yaw[0] = par[2];
    if (!(isfinite(par[0]) && isfinite(par[1]) && isfinite(par[2]))) {
        /* A = B = 0 (e.g. psi_x = 0, psi_y = pi): every psi_z closes the planes */
        yaw[0] = KG_C(0.5) * KG_PI;
        KG_P(k_top_parasitic_q)(pose, yaw, par);
    } else if (KG_FABS(yaw[0]) > KG_C(0.5) * KG_PI) {
        yaw[0] -= yaw[0] > KG_C(0.0) ? KG_PI : -KG_PI;
        KG_P(k_top_parasitic_q)(pose, yaw, par);
    }
    pose6[0] = par[0];
    pose6[1] = par[1];
    pose6[2] = pose[0];
    pose6[3] = pose[1];
    pose6[4] = pose[2];
    pose6[5] = yaw[0];
}

/* docs/conventions.md's top metric |dq|^2 + (r_c dpsi)^2, angles wrapped. */
static kg_real KG_P(top_distance)(const kg_real a[6], const kg_real b[6])
{
    kg_real s = KG_C(0.0);
    int i;
    for (i = 0; i < 3; ++i) {
        const kg_real dq = a[i] - b[i], dpsi = METRIC_R_C * KG_P(wrap)(a[3 + i] - b[3 + i]);
        s += dq * dq + dpsi * dpsi;
    }
    return s;
}

#if KG_FF_EXACT
/* The float certificate's beta and eta at x0 = (cos2, sin2) normalized (top_ff.c), both
 * upper bounds of the exact ||J^-1|| and ||J^-1 D|| there, whatever the float
 * rounding: J is the float kernel's at (cos2, sin2), within ~3 u of x0's (its error eps_J
 * <= 3 eps TOP_NOISE in the inf-norm, the bound measured for D; measured for J in
 * tests/test_top_fk_tracking.py), so ||J_exact^-1|| <= beta / (1 - beta
 * eps_J) with beta the computed ||J^-1|| (inflated by 32 eps cond for the adjugate's
 * rounding); D from top_residual_ff to TOP_FF_NOISE + eps |D|; with s = J^-1 D solved in
 * float and r = D - J s (fmaf, rounding <= 4 eps (|D| + |J| |s|)), J_exact^-1 D_exact =
 * s + J_exact^-1 (r + (J - J_exact) s + (D_exact - D)), so eta = |s| + beta (|r| +
 * rounding + eps_J |s| + D's bound). Returns 0 where a bound fails (singular). */
static int KG_P(top_ff_eta)(const KG_P(ff) cos1f[3], const KG_P(ff) sin1f[3], const kg_real J[9],
                            const kg_real cos2[3], const kg_real sin2[3], kg_real *beta_out,
                            kg_real *eta_out)
{
    const kg_real eps_j = KG_C(3.0) * KG_EPS * TOP_NOISE;
    kg_real D[3], s[3], beta, jnorm = KG_C(0.0), smax = KG_C(0.0);
    kg_real dmax = KG_C(0.0), rmax = KG_C(0.0), scale;
    KG_P(ff) c2f[3], s2f[3];
    int i;
    for (i = 0; i < 3; ++i) { /* x0: exactly on the unit circle */
        KG_P(ff_unit)(cos2[i], sin2[i], &c2f[i], &s2f[i]);
    }
    KG_P(top_residual_ff)(cos1f, sin1f, c2f, s2f, D);
    if (!KG_P(solve3)(J, D, s)) {
        return 0;
    }
    for (i = 0; i < 3; ++i) {
        const kg_real row = KG_FABS(J[3 * i]) + KG_FABS(J[3 * i + 1]) + KG_FABS(J[3 * i + 2]);
        const kg_real r = fmaf(-J[3 * i], s[0], fmaf(-J[3 * i + 1], s[1], fmaf(-J[3 * i + 2], s[2], D[i])));
        const kg_real js = KG_FABS(J[3 * i]) * KG_FABS(s[0]) + KG_FABS(J[3 * i + 1]) * KG_FABS(s[1]) +
                           KG_FABS(J[3 * i + 2]) * KG_FABS(s[2]);
        const kg_real rb = KG_FABS(r) + KG_C(4.0) * KG_EPS * (KG_FABS(D[i]) + js);
        jnorm = row > jnorm ? row : jnorm;
        smax = KG_FABS(s[i]) > smax ? KG_FABS(s[i]) : smax;
        dmax = KG_FABS(D[i]) > dmax ? KG_FABS(D[i]) : dmax;
        rmax = rb > rmax ? rb : rmax;
    }
    beta = KG_P(inv_norm3)(J);
    beta *= KG_C(1.0) + KG_C(32.0) * KG_EPS * beta * jnorm;
    scale = KG_C(1.0) - beta * eps_j;
    if (!(scale >= KG_C(0.5)) || !isfinite(beta)) {
        return 0;
    }
    beta /= scale;
    /* (1 + 1e-5): this sum's own rounding */
    *eta_out = (smax + beta * (rmax + eps_j * smax + TOP_FF_NOISE + KG_EPS * dmax)) *
               (KG_C(1.0) + KG_C(1e-5));
    *beta_out = beta;
    return 1;
}
#endif

/* The tracking fast path (NumPy: _top_tracked): Newton from the passive angles of the
 * previous pose, certified a posteriori, answering only where it provably gives the
 * global answer (the mode nearest previous among all). The certificate, in theta2 with
 * the inf-norm: J, D at x0, the iterate before the last step, beta = ||J^-1||,
 * eta = ||step|| + beta TOP_NOISE eps (D's rounding), gamma (top_gamma). Kantorovich
 * (Ortega and Rheinboldt 12.6.2): h = beta gamma eta <= 1/2 proves a root x* within
 * t* = (1 - sqrt(1 - 2h)) / (beta gamma) <= 2 eta of x0, hence within t* - eta <= eta of
 * the returned iterate x0 - step, and no other within t** = (1 + sqrt(1 - 2h)) /
 * (beta gamma) of x0, hence none within R = t** - t* = 2 sqrt(1 - 2h) / (beta gamma) of
 * x* (R capped at pi / 2: the ball stays one on the torus). Any other mode then differs
 * from x* in some leg by >= R (wrapped), so its S joint, on a circle of radius l_2,i
 * about its knee, lies >= 2 l_2,min sin(R / 2) away; and an S joint moves by at most |dq| + r_c
 * (|dpsi_x| + |dpsi_y| + |dpsi_z|) <= 2 d (d: the metric's distance, Cauchy-Schwarz),
 * so that mode is >= l_2,min sin(R / 2) from x*'s pose. With d0 = d(previous, answer)
 * and e = TOP_POSE_PER_RAD l_2,max eta bounding the answer's own pose error (|answer -
 * x*| <= eta), 2 (d0 + e) < l_2,min sin(R / 2) leaves no other mode nearer. (Until issue 14 this
 * took h <= 1/4 and R = 1 / (beta gamma) - eta: the same proof, with R 1.4-2 times
 * smaller.) Returns 1 with pose6 and limits filled, else 0 (the global solve decides). */
static KG_NOINLINE int KG_P(top_tracked)(const kg_real theta1[3], const kg_real previous[3],
                               const kg_real prev6[6], kg_real pose6[6], KG_P(top_terms) *limits)
{
    kg_real theta[6], cos1[3], sin1[3], cos2[3], sin2[3], D[3], J[9], det[1], step[3];
    kg_real m12[9], m13[9], m23[9], knee[3], s_above[3], cos_sum[1];
#if KG_FF_EXACT
    kg_real cos0[3], sin0[3]; /* x0, the iterate before the last step */
#endif
    kg_real beta, gamma, eta, h, radius, smax = KG_C(0.0), d0, e, e_joint;
    int it, i;
#if KG_FF_EXACT
    KG_P(ff) cos1f[3], sin1f[3];
#endif
    if (KG_P(top_ik_full)(previous, theta, 0) != KG_U(OK)) {
        return 0;
    }
    for (i = 0; i < 3; ++i) {
#if KG_FF_EXACT
        /* cos/sin of theta1 in float-float for the certificate; their float rounding
         * for Newton (cheaper than libm's cosf, sinf) */
        if (!KG_P(ff_cos_sin)(theta1[i], &cos1f[i], &sin1f[i])) {
            return 0;
        }
        cos1[i] = cos1f[i].hi + cos1f[i].lo;
        sin1[i] = sin1f[i].hi + sin1f[i].lo;
#else
        cos1[i] = KG_COS(theta1[i]);
        sin1[i] = KG_SIN(theta1[i]);
#endif
        cos2[i] = KG_COS(theta[3 + i]);
        sin2[i] = KG_SIN(theta[3 + i]);
    }
    for (it = 0; it < KG_TRACK_STEPS; ++it) {
#if KG_FF_EXACT
        for (i = 0; i < 3; ++i) { /* back onto the unit circle (to ~3 u): J is then x0's */
            const kg_real g = cos2[i] * cos2[i] + sin2[i] * sin2[i] - KG_C(1.0);
            cos2[i] -= KG_C(0.5) * g * cos2[i];
            sin2[i] -= KG_C(0.5) * g * sin2[i];
        }
#endif
        KG_P(k_top_constraints_trig)(cos1, sin1, cos2, sin2, D, J, det);
        if (!KG_P(solve3)(J, D, step)) {
            return 0;
        }
#if KG_FF_EXACT
        KG_P(copy)(cos0, cos2, 3);
        KG_P(copy)(sin0, sin2, 3);
#endif
        smax = KG_C(0.0);
        for (i = 0; i < 3; ++i) {
            KG_P(step_trig)(&theta[3 + i], step[i], &cos2[i], &sin2[i]);
            smax = KG_FABS(step[i]) > smax ? KG_FABS(step[i]) : smax;
        }
        if (smax <= KG_TRACK_TOL) {
            break; /* at the rounding floor: the certificate below decides */
        }
    }
    KG_P(k_top_pair_forms)(cos1, sin1, m12, m13, m23);
    gamma = KG_P(top_gamma)(m12, m13, m23);
#if KG_FF_EXACT
    /* Float: the certificate at x0 = the iterate before the last step (J there from the
     * loop), D there in float-float (top_ff.c, known to TOP_FF_NOISE) instead of float's
     * eps TOP_NOISE. */
    if (!KG_P(finite)(cos2, 3) || !KG_P(finite)(sin2, 3) ||
        !KG_P(top_ff_eta)(cos1f, sin1f, J, cos0, sin0, &beta, &eta)) {
        return 0;
    }
    h = beta * gamma * eta;
    if (!(h <= KG_C(0.5))) {
        return 0;
    }
    /* x0 is within t* = 2 eta / (1 + sqrt(1 - 2h)) <= 2 eta of x*, the answer (x0 moved
     * by the last float step, its trig rounded: 4 eps) within t* + smax + 4 eps */
    e_joint = KG_C(2.0) * eta / (KG_C(1.0) + KG_SQRT(KG_C(1.0) - KG_C(2.0) * h)) + smax +
              KG_C(4.0) * KG_EPS;
#else
    beta = KG_P(inv_norm3)(J);
    eta = smax + beta * KG_EPS * TOP_NOISE;
    h = beta * gamma * eta;
    if (!(h <= KG_C(0.5)) || !KG_P(finite)(cos2, 3) || !KG_P(finite)(sin2, 3)) {
        return 0;
    }
    e_joint = eta; /* the answer x0 - step is within t* - eta <= eta of x* */
#endif
    radius = KG_C(2.0) * KG_SQRT(KG_C(1.0) - KG_C(2.0) * h) / (beta * gamma);
    radius = radius < KG_C(0.5) * KG_PI ? radius : KG_C(0.5) * KG_PI;
    KG_P(k_top_fk_terms)(cos1, sin1, cos2, sin2, pose6, knee, s_above, limits->cos_tilt,
                           limits->link_c, cos_sum);
    if (KG_FABS(pose6[5]) > KG_C(0.5) * KG_PI) { /* the principal branch, as top_mode_pose */
        pose6[3] = KG_P(wrap)(pose6[3] + KG_PI);
        pose6[4] = KG_P(wrap)(KG_PI - pose6[4]);
        pose6[5] = KG_P(wrap)(pose6[5] + KG_PI);
    }
    /* e's factor holds for |psi_y| <= pi / 3 (the Euler rates stay bounded). */
    if (!KG_P(finite)(pose6, 6) || !(KG_FABS(pose6[4]) <= KG_C(1.0471975511965976))) {
        return 0;
    }
    d0 = KG_SQRT(KG_P(top_distance)(pose6, prev6));
    e = TOP_POSE_PER_RAD * L_2_MAX * e_joint + TOP_POSE_ROUNDING;
    return KG_C(2.0) * (d0 + e) < L_2_MIN * KG_SIN(KG_C(0.5) * radius);
}
