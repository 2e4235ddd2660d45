/* Inverse kinematics of the bottom 3-PRR module and its working-mode rules 1-3 (the C
 * twin of plain/ik.py's bottom_ik and bottom_fk.py's mode test).
 * The including file defines the derived kernels KG_P(k_bottom_ik_terms),
 * KG_P(k_bottom_mode_terms), KG_P(k_bottom_mode_terms_trig); the geometry constants
 * rod_sides, rail_inside_sign, stroke_min, stroke_max, HOME_DET_A_SIGN; POSE_ANGLE_MAX;
 * kg_real, KG_C, KG_FABS, KG_SQRT; results.c.
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

/* docs/conventions.md's bottom working mode, rules 1-3, from bottom_mode_terms. */
static int KG_P(bottom_rules)(const kg_real side[3], const kg_real det_a[1],
                                const kg_real offset[6])
{
    int i;
    for (i = 0; i < 3; ++i) {
        if (!(side[i] * rod_sides[i] > KG_C(0.0))) {
            return 0;
        }
    }
    for (i = 0; i < 6; ++i) {
        if (!(offset[i] * rail_inside_sign[i] > KG_C(0.0))) {
            return 0;
        }
    }
    return det_a[0] * HOME_DET_A_SIGN > KG_C(0.0);
}

static int KG_P(bottom_in_mode)(const kg_real d[3], const kg_real pose[3])
{
    kg_real side[3], det_a[1], offset[6];
    KG_P(k_bottom_mode_terms)(d, pose, side, det_a, offset);
    return KG_P(bottom_rules)(side, det_a, offset);
}

/* The same for a candidate (p_x, p_y, phi, cos phi, sin phi) of the FK. */
static int KG_P(candidate_in_mode)(const kg_real d[3], const kg_real cand[5])
{
    kg_real side[3], det_a[1], offset[6], pose_cs[4];
    pose_cs[0] = cand[0];
    pose_cs[1] = cand[1];
    pose_cs[2] = cand[3];
    pose_cs[3] = cand[4];
    KG_P(k_bottom_mode_terms_trig)(d, pose_cs, side, det_a, offset);
    return KG_P(bottom_rules)(side, det_a, offset);
}

int KG_P(bottom_ik)(const kg_real pose[3], kg_real d[3], KG_P(fail) *fail)
{
    kg_real proj[3], disc[3], out[3];
    int i;
    if (!KG_P(finite)(pose, 3) || !(KG_FABS(pose[2]) <= POSE_ANGLE_MAX)) {
        return KG_P(fail_with)(fail, KG_U(BAD_INPUT), 0, KG_U(LIMIT_NONE));
    }
    KG_P(k_bottom_ik_terms)(pose, proj, disc);
    for (i = 0; i < 3; ++i) {
        if (disc[i] < KG_C(0.0)) {
            return KG_P(fail_with)(fail, KG_U(UNREACHABLE), i + 1, KG_U(LIMIT_RAIL_REACH));
        }
    }
    for (i = 0; i < 3; ++i) {
        out[i] = proj[i] - rod_sides[i] * KG_SQRT(disc[i]);
    }
    for (i = 0; i < 3; ++i) {
        if (out[i] < stroke_min[i] || out[i] > stroke_max[i]) {
            return KG_P(fail_with)(fail, KG_U(JOINT_LIMIT), i + 1, KG_U(LIMIT_STROKE));
        }
    }
    /* Rule 1 holds by the choice of root; rules 2 and 3 decide whether the pose lies in
     * the working mode's region at all (beyond det A = 0 it belongs to another mode). */
    if (!KG_P(bottom_in_mode)(out, pose)) {
        return KG_P(fail_with)(fail, KG_U(WRONG_MODE), 0, KG_U(LIMIT_NONE));
    }
    if (!KG_P(finite)(out, 3)) { /* overflow of a huge but finite input */
        return KG_P(fail_with)(fail, KG_U(BAD_INPUT), 0, KG_U(LIMIT_NONE));
    }
    KG_P(copy)(d, out, 3);
    return KG_P(fail_with)(fail, KG_U(OK), 0, KG_U(LIMIT_NONE));
}
