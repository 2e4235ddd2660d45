/* The top FK's tracking fast path: Newton from the previous state's joints, accepted only
 * where a Kantorovich certificate proves the one solution near it is the previous
 * mode's (the C twin of plain/top_tracking.py; the metric of top_terms.py).
 * The including file defines the derived kernels KG_P(k_top_parasitic_q),
 * KG_P(k_top_constraints_trig), KG_P(k_top_pair_forms), KG_P(k_top_fk_terms); the
 * geometry constants METRIC_R_C, L_2_MIN, L_2_MAX, TOP_NOISE, TOP_POSE_PER_RAD; the
 * settings KG_TRACK_STEPS, KG_TRACK_TOL, KG_EPS; KG_NOINLINE; the scalar math;
 * results.c, linalg3.c, step_trig.c, top_ik.c, top_newton.c.
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

/* (q_x, q_y, q_z, psi_x, psi_y, psi_z) of a top pose with psi_z = atan(...), the
 * principal branch of Eq. 15 whatever the sign of cos psi_x + cos psi_y (NumPy:
 * _top_pose6_principal): a previous state in the form the modes are compared in. */
static void KG_P(top_pose6_principal)(const kg_real pose[3], kg_real pose6[6])
{
    const kg_real sx = KG_SIN(pose[1]), cx = KG_COS(pose[1]);
    const kg_real sy = KG_SIN(pose[2]), cy = KG_COS(pose[2]);
    kg_real yaw[1], q[2];
    yaw[0] = KG_ATAN(-sx * sy / (cx + cy));
    if (!isfinite(yaw[0])) {
        yaw[0] = KG_C(0.5) * KG_PI;
    }
    KG_P(k_top_parasitic_q)(pose, yaw, q);
    pose6[0] = q[0];
    pose6[1] = q[1];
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
        /* 1e-6 relative: sigma's own rounding, on the safe side */
        const kg_real g = (col + row + KG_C(4.0) * sigma) * (KG_C(1.0) + KG_C(1e-6));
        worst = g > worst ? g : worst;
    }
    return worst;
}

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
    kg_real beta, gamma, eta, h, radius, smax = KG_C(0.0), d0, e;
    int it, i;
    if (KG_P(top_ik_full)(previous, theta, 0) != KG_U(OK)) {
        return 0;
    }
    for (i = 0; i < 3; ++i) {
        cos1[i] = KG_COS(theta1[i]);
        sin1[i] = KG_SIN(theta1[i]);
        cos2[i] = KG_COS(theta[3 + i]);
        sin2[i] = KG_SIN(theta[3 + i]);
    }
    for (it = 0; it < KG_TRACK_STEPS; ++it) {
        KG_P(k_top_constraints_trig)(cos1, sin1, cos2, sin2, D, J, det);
        if (!KG_P(solve3)(J, D, step)) {
            return 0;
        }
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
    beta = KG_P(inv_norm3)(J);
    eta = smax + beta * KG_EPS * TOP_NOISE;
    h = beta * gamma * eta;
    if (!(h <= KG_C(0.5)) || !KG_P(finite)(cos2, 3) || !KG_P(finite)(sin2, 3)) {
        return 0;
    }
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
    e = TOP_POSE_PER_RAD * L_2_MAX * eta;
    return KG_C(2.0) * (d0 + e) < L_2_MIN * KG_SIN(KG_C(0.5) * radius);
}
