/* Calls every public function of one generated kinematics library on one input row
 * and checks the library's contract; used by the libFuzzer target (fuzz_kinematics.c)
 * and by the sanitizer driver (driver_main.c). Compile with
 *   -DKG_GEOMETRY=paper_table1 -DKG_GEOMETRY_UC=PAPER_TABLE1 -I generated/paper_table1/c
 * A broken contract calls abort(): the fuzzer and the sanitizer run report it.
 *
 * The contract (see the generated header):
 *  - every status is one of the enum's codes; fail->leg in 0..6, fail->limit a code;
 *  - on success every output is finite; on failure the outputs are not touched
 *    (they keep the sentinel written before the call), except jacobian's dets.
 */
#ifndef KG_EXERCISE_H
#define KG_EXERCISE_H

#include <math.h>
#include <stdlib.h>

#define KG_CAT2(a, b) a##_##b
#define KG_CAT(a, b) KG_CAT2(a, b)
#define KG_FN(name) KG_CAT(KG_GEOMETRY, name)
#define KG_STR2(x) #x
#define KG_STR(x) KG_STR2(x)
#define KG_HEADER_OF(g) KG_STR(g##_kinematics.h)
#define KG_HEADER_X(g) KG_HEADER_OF(g)
#include KG_HEADER_X(KG_GEOMETRY)

#define KG_ROW 21 /* pose 6, q 6, previous 6, seed 3 */
/* top_fk_joints' Newton budget (the header): without a seed one run from the estimate,
 * then, if it leaves the working mode, 8 continuation runs and a last run, each at most
 * NEWTON_MAX_ITER iterations; with a seed one run of at most NEWTON_SEEDED_MAX_ITER. */
#define KG_NEWTON_MAX KG_CAT(KG_GEOMETRY_UC, NEWTON_MAX_ITER)
#define KG_NEWTON_SEEDED_MAX KG_CAT(KG_GEOMETRY_UC, NEWTON_SEEDED_MAX_ITER)
#define KG_TOP_ITER_BOUND (10 * KG_NEWTON_MAX)
#define KG_SENTINEL ((kg_real)-12345.0)
#define KG_NFUNC 19
#define KG_TOP_MODES KG_CAT(KG_GEOMETRY_UC, TOP_MODES)
#define KG_STATUS_MAX 7 /* AMBIGUOUS, the last code */

static void kg_fill(kg_real *x, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        x[i] = KG_SENTINEL;
    }
}

/* Outputs after a call: finite on success, untouched on failure. */
static void kg_expect(int status, const kg_real *x, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (status == 0 ? !isfinite(x[i]) : x[i] != KG_SENTINEL) {
            abort();
        }
    }
}

static void kg_expect_fail(int status, const KG_FN(fail) * f)
{
    if (status < 0 || status > KG_STATUS_MAX || f->leg < 0 || f->leg > 6 || f->limit < 0 || f->limit > 6) {
        abort();
    }
    if (status == 0 && (f->leg != 0 || f->limit != 0)) {
        abort();
    }
}

/* Runs every function on one row; statuses[KG_NFUNC] receives their return codes. */
static void kg_exercise(const kg_real *row, int *statuses)
{
    const kg_real *pose = row, *q = row + 6, *prev = row + 12, *seed = row + 18;
    kg_real out[36], out2[36], dets[4], modes[KG_CAT(KG_GEOMETRY_UC, BOTTOM_MODES)][3];
    KG_FN(fail) f;
    int s, k = 0, n_modes = -1, iters = -1;

#define KG_CALL(n_out, call)        \
    do {                            \
        kg_fill(out, 36);           \
        s = call;                   \
        kg_expect(s, out, n_out);   \
        kg_expect_fail(s, &f);      \
        statuses[k++] = s;          \
    } while (0)
#define KG_CALL_NOFAIL(n_out, call) \
    do {                            \
        kg_fill(out, 36);           \
        s = call;                   \
        kg_expect(s, out, n_out);   \
        if (s < 0 || s > KG_STATUS_MAX) { \
            abort();                \
        }                           \
        statuses[k++] = s;          \
    } while (0)

    KG_CALL(3, KG_FN(bottom_ik)(pose, out, &f));
    KG_CALL(3, KG_FN(bottom_fk)(q, out, &f));
    KG_CALL(3, KG_FN(bottom_fk_nearest)(q, prev, out, &f));
    kg_fill(&modes[0][0], 3 * KG_CAT(KG_GEOMETRY_UC, BOTTOM_MODES));
    s = KG_FN(bottom_fk_all)(q, modes, &n_modes, &f);
    kg_expect_fail(s, &f);
    if (s == 0) {
        if (n_modes < 1 || n_modes > KG_CAT(KG_GEOMETRY_UC, BOTTOM_MODES)) {
            abort();
        }
        kg_expect(0, &modes[0][0], 3 * n_modes);
    } else if (n_modes != -1) {
        abort();
    }
    statuses[k++] = s;
    KG_CALL(3, KG_FN(top_ik)(pose + 3, out, &f));
    KG_CALL(6, KG_FN(top_ik_full)(pose + 3, out, &f));
    KG_CALL(3, KG_FN(top_fk_joints)(q + 3, 0, out, &iters, &f));
    if (iters < 0 || iters > KG_TOP_ITER_BOUND) {
        abort();
    }
    iters = -1;
    KG_CALL(3, KG_FN(top_fk_joints)(q + 3, seed, out, &iters, &f));
    if (iters < 0 || iters > KG_NEWTON_SEEDED_MAX) {
        abort();
    }
    KG_CALL(3, KG_FN(top_fk)(q + 3, out, &f));
    KG_CALL(3, KG_FN(top_fk_nearest)(q + 3, prev + 3, out, &f));
    KG_CALL(6, KG_FN(top_fk6)(q + 3, prev + 3, out, &f));
    KG_CALL_NOFAIL(3, KG_FN(parasitic)(pose + 3, out));
    KG_CALL(6, KG_FN(ik)(pose, out, &f));
    KG_CALL(6, KG_FN(fk)(q, out, &f));
    KG_CALL(6, KG_FN(fk_nearest)(q, prev, out, &f));
    KG_CALL_NOFAIL(16, KG_FN(transform)(pose, out));
    KG_CALL_NOFAIL(3, KG_FN(needle_tip)(pose, out));
    kg_fill(out2, 36);
    kg_fill(dets, 4);
    KG_CALL(36, KG_FN(jacobian)(q, pose, out, out2, dets, &f));
    kg_expect(s, out2, 36);
    {
        /* singularity: dets alone, the same numbers as jacobian's whenever it succeeds;
         * BAD_INPUT exactly where jacobian's inputs are not finite. */
        kg_real dets2[4];
        const int js = s;
        int i;
        kg_fill(dets2, 4);
        s = KG_FN(singularity)(q, pose, dets2);
        if (s != 0 && s != 1) {
            abort();
        }
        kg_expect(s, dets2, 4);
        if (js == 0) {
            if (s != 0) {
                abort();
            }
            for (i = 0; i < 4; ++i) {
                if (dets2[i] != dets[i]) {
                    abort();
                }
            }
        }
        if (js == 1 && s != 1) {
            abort(); /* jacobian's BAD_INPUT is non-finite input, singularity's too */
        }
    }
    {
        /* top_fk_all: n_modes in 1..TOP_MODES and that many finite modes on success;
         * nothing written on failure. */
        kg_real tp[KG_TOP_MODES][3], tt[KG_TOP_MODES][3], ta[KG_TOP_MODES];
        kg_fill(&tp[0][0], 3 * KG_TOP_MODES);
        kg_fill(&tt[0][0], 3 * KG_TOP_MODES);
        kg_fill(ta, KG_TOP_MODES);
        n_modes = -1;
        s = KG_FN(top_fk_all)(q + 3, tp, tt, ta, &n_modes, &f);
        kg_expect_fail(s, &f);
        if (s == 0) {
            if (n_modes < 1 || n_modes > KG_TOP_MODES) {
                abort();
            }
            kg_expect(0, &tp[0][0], 3 * n_modes);
            kg_expect(0, &tt[0][0], 3 * n_modes);
            kg_expect(0, ta, n_modes);
        } else {
            if (n_modes != -1) {
                abort();
            }
            kg_expect(s, &tp[0][0], 3 * KG_TOP_MODES);
            kg_expect(s, ta, KG_TOP_MODES);
        }
        statuses[k++] = s;
    }
#undef KG_CALL
#undef KG_CALL_NOFAIL
}

#endif
