/* Newton's angle update with its cos/sin carried along: angle addition with Taylor
 * polynomials for small steps, libm (of a wrapped angle) beyond.
 * The including file defines kg_real, KG_C, KG_FABS, KG_COS, KG_SIN, KG_SMALL_STEP and
 * KG_P(wrap) (results.c).
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

/* (c, s) = cos/sin(x) becomes cos/sin(x - h): angle addition, with sin h and cos h as
 * Taylor polynomials where |h| <= KG_SMALL_STEP (first omitted terms h^11/11! and
 * h^10/10!, below 1e-19 at 0.05), libm of x - h beyond. Newton's steps after the first
 * are small, so this replaces a sincos per angle and iteration by a few multiplications. */
static void KG_P(step_trig)(kg_real *x, kg_real h, kg_real *c, kg_real *s)
{
    *x -= h;
    if (KG_FABS(h) <= KG_SMALL_STEP) {
        /* Horner in u = h^2 with the Taylor coefficients (-1)^k / (2k+1)!, (-1)^k / (2k)!:
         * multiplications only (a division costs ten of them). */
        const kg_real u = h * h;
        const kg_real sh = h + h * u * (KG_C(-1.6666666666666666e-01) +
                                        u * (KG_C(8.3333333333333332e-03) +
                                             u * (KG_C(-1.9841269841269841e-04) +
                                                  u * KG_C(2.7557319223985893e-06))));
        const kg_real ch = KG_C(1.0) + u * (KG_C(-0.5) +
                                            u * (KG_C(4.1666666666666664e-02) +
                                                 u * (KG_C(-1.3888888888888889e-03) +
                                                      u * KG_C(2.4801587301587302e-05))));
        const kg_real cn = *c * ch + *s * sh;
        *s = *s * ch - *c * sh;
        *c = cn;
    } else {
        /* A wild step (near a singularity, from a poor or hostile seed) can throw x to
         * 1e6 rad and more, where libm's sin/cos switch to their exact argument reduction
         * (newlib sinf: some 4,000 instructions beyond 2^7 pi/2, against ~100). No
         * converging run goes beyond 64 rad; there the trig is taken of x wrapped into
         * [-pi, pi) (fmod, exact: a loop over the exponent difference), and beyond 2^20
         * rad, where that loop grows to a thousand steps and the angle carries no
         * information for Newton, of 0. This bounds an iteration's cost; the iterate
         * itself is kept, so the run ends as it would (almost always NO_CONVERGENCE). */
        const kg_real ax = KG_FABS(*x);
        const kg_real r = ax > KG_C(64.0) ? (ax <= KG_C(1048576.0) ? KG_P(wrap)(*x) : KG_C(0.0)) : *x;
        *c = KG_COS(r);
        *s = KG_SIN(r);
    }
}
