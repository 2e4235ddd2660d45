/* Inverse kinematics of the top 3-RRS module (closed form, Eq. 20) and its joint limit
 * checks (the C twin of plain/ik.py's top_ik_full, top_ik).
 * The including file defines the derived kernel KG_P(k_top_ik_solution); the geometry
 * constants THETA_MIN, THETA_MAX, COS_TILT_LIMIT, COS_CONE_LIMIT, HOME_DET_TOP_SIGN,
 * home_link_c; POSE_ANGLE_MAX; the scalar math; results.c.
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

static kg_real KG_P(clip1)(kg_real x)
{
    return x < KG_C(-1.0) ? KG_C(-1.0) : (x > KG_C(1.0) ? KG_C(1.0) : x);
}

/* The S-joint cone limit from the upper links in {c} (as check_top_limits). */
static int KG_P(check_cones)(const kg_real link_c[9], KG_P(fail) *fail)
{
    int i;
    for (i = 0; i < 3; ++i) {
        const kg_real c = link_c[3 * i] * home_link_c[3 * i] +
                          link_c[3 * i + 1] * home_link_c[3 * i + 1] +
                          link_c[3 * i + 2] * home_link_c[3 * i + 2];
        if (c < COS_CONE_LIMIT) {
            return KG_P(fail_with)(fail, KG_U(JOINT_LIMIT), i + 1, KG_U(LIMIT_CONE));
        }
    }
    return KG_U(OK);
}

/* One fused kernel (top_ik_solution) gives the angles and every quantity the checks
 * need, so the trig of the pose and of the angles is shared; the checks then run in
 * the NumPy order (first cause wins). Its outputs past k1, k2 are used only once
 * |k1|, |k2| <= 1 is known, where acos needs no clipping. */
int KG_P(top_ik_full)(const kg_real pose[3], kg_real theta[6], KG_P(fail) *fail)
{
    kg_real k1[3], k2[3], out[6], knee[3], s_above[3], cos_tilt[1], link_c[9], det[1];
    int i, status;
    if (!KG_P(finite)(pose, 3) || !(KG_FABS(pose[1]) <= POSE_ANGLE_MAX) ||
        !(KG_FABS(pose[2]) <= POSE_ANGLE_MAX)) {
        return KG_P(fail_with)(fail, KG_U(BAD_INPUT), 0, KG_U(LIMIT_NONE));
    }
    KG_P(k_top_ik_solution)(pose, k1, k2, out, knee, s_above, cos_tilt, link_c, det);
    for (i = 0; i < 3; ++i) {
        if (KG_FABS(k1[i]) > KG_C(1.0) || KG_FABS(k2[i]) > KG_C(1.0)) {
            return KG_P(fail_with)(fail, KG_U(UNREACHABLE), i + 1, KG_U(LIMIT_LEG_REACH));
        }
    }
    for (i = 0; i < 3; ++i) {
        if (out[i] < THETA_MIN || out[i] > THETA_MAX) {
            return KG_P(fail_with)(fail, KG_U(JOINT_LIMIT), i + 1, KG_U(LIMIT_ACTIVE_ANGLE));
        }
    }
    if (cos_tilt[0] < COS_TILT_LIMIT) {
        return KG_P(fail_with)(fail, KG_U(JOINT_LIMIT), 0, KG_U(LIMIT_TILT));
    }
    status = KG_P(check_cones)(link_c, fail);
    if (status != KG_U(OK)) {
        return status;
    }
    if (pose[0] <= KG_C(0.0)) {
        return KG_P(fail_with)(fail, KG_U(UNREACHABLE), 0, KG_U(LIMIT_NONE));
    }
    for (i = 0; i < 3; ++i) {
        if (s_above[i] <= KG_C(0.0)) {
            return KG_P(fail_with)(fail, KG_U(UNREACHABLE), i + 1, KG_U(LIMIT_LEG_REACH));
        }
    }
    /* docs/conventions.md rule 4: beyond det(dD/dtheta_i2) = 0 the pose belongs to another mode. */
    if (det[0] * HOME_DET_TOP_SIGN <= KG_C(0.0)) {
        return KG_P(fail_with)(fail, KG_U(WRONG_MODE), 0, KG_U(LIMIT_NONE));
    }
    if (!KG_P(finite)(out, 6)) { /* overflow of a huge but finite input */
        return KG_P(fail_with)(fail, KG_U(BAD_INPUT), 0, KG_U(LIMIT_NONE));
    }
    KG_P(copy)(theta, out, 6);
    return KG_P(fail_with)(fail, KG_U(OK), 0, KG_U(LIMIT_NONE));
}

int KG_P(top_ik)(const kg_real pose[3], kg_real theta1[3], KG_P(fail) *fail)
{
    kg_real theta[6];
    const int status = KG_P(top_ik_full)(pose, theta, fail);
    if (status == KG_U(OK)) {
        KG_P(copy)(theta1, theta, 3);
    }
    return status;
}
