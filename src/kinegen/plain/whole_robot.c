/* The whole robot: both modules' solvers joined (top legs numbered 4..6), and the pose
 * maps (parasitic motion, transform, needle tip, singularity, Jacobian) over their
 * derived kernels (the C twin of plain/whole_robot.py).
 * The including file defines the derived kernels KG_P(k_top_parasitic),
 * KG_P(k_robot_transform), KG_P(k_bottom_jacobian), KG_P(k_top_jacobian),
 * KG_P(k_robot_twist_map); kg_real, KG_C, KG_FABS, POSE_ANGLE_MAX; results.c,
 * bottom_ik.c, bottom_fk.c, top_ik.c, top_fk.c.
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

/* The pose maps' input test: x (n) finite and its angles x[a], x[b], x[c] within
 * POSE_ANGLE_MAX (as the IK's): beyond ~200 rad libm's exact argument reduction costs
 * some 4,000 instructions per sin/cos on a Cortex-M4F (issue 14), and no pose or joint
 * state needs such an angle. a < 0: no third angle. NaN fails too. */
static int KG_P(map_input_ok)(const kg_real *x, int n, int a, int b, int c)
{
    return KG_P(finite)(x, n) && KG_FABS(x[a]) <= POSE_ANGLE_MAX &&
           KG_FABS(x[b]) <= POSE_ANGLE_MAX && (c < 0 || KG_FABS(x[c]) <= POSE_ANGLE_MAX);
}

/* A pose (6): phi, psi_x, psi_y; actuators q (6): theta_11..theta_31. */
#define KG_POSE_OK(pose) KG_P(map_input_ok)(pose, 6, 2, 4, 5)
#define KG_Q_OK(q) KG_P(map_input_ok)(q, 6, 3, 4, 5)

int KG_P(parasitic)(const kg_real top_pose[3], kg_real out[3])
{
    kg_real par[3];
    if (!KG_P(map_input_ok)(top_pose, 3, 1, 2, -1)) {
        return KG_U(BAD_INPUT);
    }
    KG_P(k_top_parasitic)(top_pose, par);
    if (!KG_P(finite)(par, 3)) {
        return KG_U(BAD_INPUT);
    }
    KG_P(copy)(out, par, 3);
    return KG_U(OK);
}

/* A top module failure as a whole-robot failure: top legs are 4..6. */
static int KG_P(top_leg)(KG_P(fail) *fail, int status)
{
    if (fail != 0 && status != KG_U(OK) && fail->leg > 0) {
        fail->leg += 3;
    }
    return status;
}

int KG_P(ik)(const kg_real pose[6], kg_real q[6], KG_P(fail) *fail)
{
    kg_real out[6];
    int status = KG_P(bottom_ik)(pose, out, fail);
    if (status != KG_U(OK)) {
        return status;
    }
    status = KG_P(top_leg)(fail, KG_P(top_ik)(pose + 3, out + 3, fail));
    if (status != KG_U(OK)) {
        return status;
    }
    KG_P(copy)(q, out, 6);
    return KG_U(OK);
}

static int KG_P(fk_from)(const kg_real q[6], const kg_real previous[6], kg_real pose[6],
                           KG_P(fail) *fail)
{
    kg_real out[6];
    int status = previous != 0 ? KG_P(bottom_fk_nearest)(q, previous, out, fail)
                               : KG_P(bottom_fk)(q, out, fail);
    if (status != KG_U(OK)) {
        return status;
    }
    status = KG_P(top_leg)(fail, KG_P(top_fk_nearest)(q + 3, previous != 0 ? previous + 3 : 0,
                                                          out + 3, fail));
    if (status != KG_U(OK)) {
        return status;
    }
    KG_P(copy)(pose, out, 6);
    return KG_U(OK);
}

int KG_P(fk)(const kg_real q[6], kg_real pose[6], KG_P(fail) *fail)
{
    return KG_P(fk_from)(q, 0, pose, fail);
}

int KG_P(fk_nearest)(const kg_real q[6], const kg_real previous[6], kg_real pose[6],
                      KG_P(fail) *fail)
{
    return KG_P(fk_from)(q, previous, pose, fail);
}

int KG_P(transform)(const kg_real pose[6], kg_real T_sc[16])
{
    kg_real T[16], tip[3];
    if (!KG_POSE_OK(pose)) {
        return KG_U(BAD_INPUT);
    }
    KG_P(k_robot_transform)(pose, T, tip);
    if (!KG_P(finite)(T, 16)) {
        return KG_U(BAD_INPUT);
    }
    KG_P(copy)(T_sc, T, 16);
    return KG_U(OK);
}

int KG_P(needle_tip)(const kg_real pose[6], kg_real tip[3])
{
    kg_real T[16], out[3];
    if (!KG_POSE_OK(pose)) {
        return KG_U(BAD_INPUT);
    }
    KG_P(k_robot_transform)(pose, T, out);
    if (!KG_P(finite)(out, 3)) {
        return KG_U(BAD_INPUT);
    }
    KG_P(copy)(tip, out, 3);
    return KG_U(OK);
}

int KG_P(singularity)(const kg_real q[6], const kg_real pose[6], kg_real dets[4])
{
    kg_real jb[9], jt[9], out[4];
    if (!KG_Q_OK(q) || !KG_POSE_OK(pose)) {
        return KG_U(BAD_INPUT);
    }
    KG_P(k_bottom_jacobian)(q, pose, jb, out, out + 1);
    KG_P(k_top_jacobian)(q + 3, pose + 3, jt, out + 2, out + 3);
    if (!KG_P(finite)(out, 4)) {
        return KG_U(BAD_INPUT); /* finite but huge inputs overflow (as parasitic) */
    }
    KG_P(copy)(dets, out, 4);
    return KG_U(OK);
}

int KG_P(jacobian)(const kg_real q[6], const kg_real pose[6], kg_real J_pose[36],
                    kg_real J_twist[36], kg_real dets[4], KG_P(fail) *fail)
{
    kg_real jb[9], jt[9], d4[4], M[36], jw[36];
    int r, c, k;
    if (!KG_Q_OK(q) || !KG_POSE_OK(pose)) {
        return KG_P(fail_with)(fail, KG_U(BAD_INPUT), 0, KG_U(LIMIT_NONE));
    }
    KG_P(k_bottom_jacobian)(q, pose, jb, d4, d4 + 1);
    KG_P(k_top_jacobian)(q + 3, pose + 3, jt, d4 + 2, d4 + 3);
    if (!KG_P(finite)(d4, 4)) {
        /* finite but huge inputs overflow: BAD_INPUT, as singularity (fuzz finding) */
        return KG_P(fail_with)(fail, KG_U(BAD_INPUT), 0, KG_U(LIMIT_NONE));
    }
    KG_P(copy)(dets, d4, 4);
    KG_P(k_robot_twist_map)(pose, M);
    /* J_twist = M J_pose with J_pose = diag(jb, jt) (3x3 blocks): the products with the
     * blocks only (no 36-entry J_pose temporary: stack on a Cortex-M4F). */
    for (r = 0; r < 6; ++r) {
        for (c = 0; c < 6; ++c) {
            const kg_real *blk = c < 3 ? jb : jt;
            const int off = c < 3 ? 0 : 3;
            kg_real s = KG_C(0.0);
            for (k = 0; k < 3; ++k) {
                s += M[6 * r + off + k] * blk[3 * k + c - off];
            }
            jw[6 * r + c] = s;
        }
    }
    /* A non-finite M (huge pose) or block: SINGULAR, as the full product made it. */
    if (d4[0] == KG_C(0.0) || d4[2] == KG_C(0.0) || !KG_P(finite)(jb, 9) ||
        !KG_P(finite)(jt, 9) || !KG_P(finite)(M, 36) || !KG_P(finite)(jw, 36)) {
        return KG_P(fail_with)(fail, KG_U(SINGULAR), 0, KG_U(LIMIT_NONE));
    }
    for (k = 0; k < 36; ++k) {
        J_pose[k] = KG_C(0.0);
    }
    for (r = 0; r < 3; ++r) {
        for (c = 0; c < 3; ++c) {
            J_pose[6 * r + c] = jb[3 * r + c];
            J_pose[6 * (r + 3) + c + 3] = jt[3 * r + c];
        }
    }
    KG_P(copy)(J_twist, jw, 36);
    return KG_P(fail_with)(fail, KG_U(OK), 0, KG_U(LIMIT_NONE));
}
