/* The status plumbing and small helpers every solver uses: the fail struct's filling,
 * the finiteness test, the copy of outputs (written only on success) and the angle wrap
 * (the C side of plain/results.py's flag/finish/wrap).
 * The including file defines kg_real, KG_C, KG_FMOD, KG_PI, the header's KG_P(fail).
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

static int KG_P(fail_with)(KG_P(fail) *fail, int status, int leg, int limit)
{
    if (fail != 0) {
        fail->leg = leg;
        fail->limit = limit;
    }
    return status;
}

static int KG_P(finite)(const kg_real *x, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(x[i])) {
            return 0;
        }
    }
    return 1;
}

static void KG_P(copy)(kg_real *to, const kg_real *from, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        to[i] = from[i];
    }
}

/* (a + pi) mod 2 pi - pi with a floored modulo, as Python's % (result in [-pi, pi)). */
static kg_real KG_P(wrap)(kg_real a)
{
    kg_real r = KG_FMOD(a + KG_PI, KG_C(2.0) * KG_PI);
    if (r < KG_C(0.0)) {
        r += KG_C(2.0) * KG_PI;
    }
    return r - KG_PI;
}
