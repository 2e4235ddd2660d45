/* The top loop closures D_ij in float-float (a value as hi + lo, two floats): the float
 * tracking certificate's residual (top_tracking.c). Float D carries a rounding bound of
 * eps TOP_NOISE (0.5 mm^2 on the default geometry), which made the certificate's eta
 * about 1e-4 rad; in float-float D is known to TOP_FF_NOISE (1e-9 x the scale), so eta
 * is the Newton step's own size (~1e-7 rad).
 * The including file defines, in float only: the geometry constants top_ff_r_b,
 * top_ff_l_1, top_ff_l_2, top_ff_zero_cos, top_ff_zero_sin (per leg), top_ff_k
 * (cos(alpha_i - alpha_j)), top_ff_s (|c_i - c_j|^2, per pair 12, 13, 23), each as
 * {hi, lo} of its double value; <math.h> (fmaf); kg_real (float), KG_C, KG_FABS.
 * Needs IEEE float arithmetic evaluated in float (FLT_EVAL_METHOD 0; -ffast-math is
 * refused by the including file): KG_FF_EXACT is 0 otherwise, and the caller keeps the
 * float bound.
 *
 * Error bound (u = 2^-24), in absolute terms: the highs are added by 2Sum and multiplied
 * by fmaf exactly, so what each operation loses is the float rounding of its low-order
 * terms (and a lo x lo product), at most 4 u^2 x the magnitudes it combines; the
 * constants are their double values to 2^-48 relative, cos/sin of theta_i1
 * (ff_cos_sin) are within 1e-11 and the normalized cos/sin of theta_i2 within 4 u^2.
 * D_ij takes under 40 operations on values below 4 x TOP_RESIDUAL_SCALE (rho^2, 2 k rho
 * rho) and depends on a cos/sin by at most 4 x the scale per unit: |error| <= (40 x 4 u^2
 * x 4 + 6 x 4 x 1e-11) x scale < 3e-10 x scale; TOP_FF_NOISE = 1e-8 x the scale keeps a
 * factor 30 (tests/test_top_fk_tracking.py measures 5e-13 x the scale against NumPy's
 * double kernel).
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

#if defined(KG_USE_FLOAT) && defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
#define KG_FF_EXACT 1
#define TOP_FF_NOISE (KG_C(1e-8) * TOP_RESIDUAL_SCALE)

/* The float-float operations are a few instructions each: always inlined where the
 * compiler allows (a call costs as much as the operation on a Cortex-M4F). */
#if defined(__GNUC__)
#define KG_FF_INLINE inline __attribute__((always_inline))
#else
#define KG_FF_INLINE inline
#endif

typedef struct KG_P(ff) {
    kg_real hi, lo;
} KG_P(ff);

/* a + b exactly as s + e (|a| >= |b| or a = 0: Dekker's Fast2Sum). */
static KG_FF_INLINE KG_P(ff) KG_P(ff_fast)(kg_real a, kg_real b)
{
    KG_P(ff) r;
    r.hi = a + b;
    r.lo = b - (r.hi - a);
    return r;
}

/* a + b exactly as s + e, any order (Knuth's 2Sum). */
static KG_FF_INLINE KG_P(ff) KG_P(ff_two_sum)(kg_real a, kg_real b)
{
    KG_P(ff) r;
    kg_real bb;
    r.hi = a + b;
    bb = r.hi - a;
    r.lo = (a - (r.hi - bb)) + (b - bb);
    return r;
}

/* x + y: the highs by 2Sum (exact), the lows added in float. The result is not
 * renormalized (|lo| may exceed half an ulp of hi): every use below takes both parts,
 * and what is lost is the float rounding of low-order terms only (see the bound). */
static KG_FF_INLINE KG_P(ff) KG_P(ff_add)(KG_P(ff) x, KG_P(ff) y)
{
    KG_P(ff) r = KG_P(ff_two_sum)(x.hi, y.hi);
    r.lo += x.lo + y.lo;
    return r;
}

static KG_FF_INLINE KG_P(ff) KG_P(ff_neg)(KG_P(ff) x)
{
    x.hi = -x.hi;
    x.lo = -x.lo;
    return x;
}

/* x y: the product of the highs exactly (fmaf), plus the cross terms in float (lo lo,
 * below u^2 |x y|, dropped); not renormalized either. */
static KG_FF_INLINE KG_P(ff) KG_P(ff_mul)(KG_P(ff) x, KG_P(ff) y)
{
    KG_P(ff) r;
    r.hi = x.hi * y.hi;
    r.lo = fmaf(x.hi, y.hi, -r.hi) + (x.hi * y.lo + x.lo * y.hi);
    return r;
}

/* cos(j / 8), sin(j / 8), j = 0..25, as {hi, lo} each (|x| < 3.1875 in one step). */
static const kg_real KG_P(ff_eighths)[26][4] = {
    {KG_C(1.0), KG_C(0.0), KG_C(0.0), KG_C(0.0)},
    {KG_C(0.9921976923942566), KG_C(-2.51649279e-08), KG_C(0.1246747300028801), KG_C(3.38234751e-09)},
    {KG_C(0.9689124226570129), KG_C(-9.46368206e-10), KG_C(0.24740396440029144), KG_C(-5.1457687e-09)},
    {KG_C(0.9305076003074646), KG_C(2.16048495e-08), KG_C(0.36627253890037537), KG_C(-9.81432802e-09)},
    {KG_C(0.8775825500488281), KG_C(1.18415446e-08), KG_C(0.4794255495071411), KG_C(-1.09029381e-08)},
    {KG_C(0.8109630942344666), KG_C(2.52707508e-08), KG_C(0.5850972533226013), KG_C(1.96178611e-08)},
    {KG_C(0.7316888570785522), KG_C(1.17952688e-08), KG_C(0.681638777256012), KG_C(-1.72326775e-08)},
    {KG_C(0.6409968733787537), KG_C(-1.52154289e-08), KG_C(0.7675434947013855), KG_C(7.53464136e-09)},
    {KG_C(0.5403022766113281), KG_C(2.92568121e-08), KG_C(0.8414709568023682), KG_C(2.80055286e-08)},
    {KG_C(0.4311765134334564), KG_C(3.36520989e-09), KG_C(0.902267575263977), KG_C(1.88351184e-08)},
    {KG_C(0.3153223693370819), KG_C(-6.94181335e-09), KG_C(0.9489846229553223), KG_C(-3.59973606e-09)},
    {KG_C(0.19454771280288696), KG_C(-4.81389995e-09), KG_C(0.980893075466156), KG_C(-1.8443e-08)},
    {KG_C(0.07073719799518585), KG_C(3.67251696e-09), KG_C(0.9974949955940247), KG_C(-8.98997055e-09)},
    {KG_C(-0.05417713522911072), KG_C(2.02174388e-10), KG_C(0.9985313415527344), KG_C(-1.01290276e-09)},
    {KG_C(-0.17824605107307434), KG_C(-4.57641791e-09), KG_C(0.983985960483551), KG_C(-1.36096139e-08)},
    {KG_C(-0.29953351616859436), KG_C(9.97902028e-09), KG_C(0.9540857672691345), KG_C(1.4340559e-08)},
    {KG_C(-0.416146844625473), KG_C(8.07833089e-09), KG_C(0.9092974066734314), KG_C(2.01522496e-08)},
    {KG_C(-0.52626633644104), KG_C(1.73673498e-09), KG_C(0.8503198027610779), KG_C(-1.29426256e-08)},
    {KG_C(-0.6281736493110657), KG_C(2.65883262e-08), KG_C(0.7780731916427612), KG_C(5.24515986e-09)},
    {KG_C(-0.7202784419059753), KG_C(-2.95507157e-08), KG_C(0.6936850547790527), KG_C(-2.28257804e-08)},
    {KG_C(-0.8011435866355896), KG_C(-2.89113444e-08), KG_C(0.5984721183776855), KG_C(2.57262709e-08)},
    {KG_C(-0.8695071935653687), KG_C(1.20993846e-08), KG_C(0.49392029643058777), KG_C(2.17950147e-09)},
    {KG_C(-0.9243023991584778), KG_C(2.05260147e-08), KG_C(0.38166099786758423), KG_C(-5.81525272e-09)},
    {KG_C(-0.964674174785614), KG_C(2.84642976e-08), KG_C(0.26344600319862366), KG_C(-9.83520287e-09)},
    {KG_C(-0.9899924993515015), KG_C(2.75105605e-09), KG_C(0.14112000167369843), KG_C(6.38616893e-09)},
    {KG_C(-0.9998623728752136), KG_C(2.77935275e-08), KG_C(0.016591891646385193), KG_C(5.82962734e-10)},
};

/* cos and sin of a float angle |x| < 3.1875 (every active angle of a revolute joint
 * reading within +-pi) in float-float, within 1e-11; returns 0 beyond (or for NaN).
 * |x| = j / 8 + d with |d| <= 1/16 (d exact: Sterbenz), the table, and Taylor in d
 * (d^2 exactly by fmaf; the rest, below 4e-5, in float: within 1e-11). */
static int KG_P(ff_cos_sin)(kg_real x, KG_P(ff) *c, KG_P(ff) *s)
{
    const kg_real ax = KG_FABS(x);
    KG_P(ff) cd, sd, C, S;
    kg_real d, d2, d2e, tail;
    int j;
    if (!(ax < KG_C(3.1875))) {
        return 0;
    }
    j = (int)(ax * KG_C(8.0) + KG_C(0.5)); /* 0..25 (26 at ax = 3.1875: declined above) */
    d = ax - (kg_real)j * KG_C(0.125);
    d2 = d * d;
    d2e = fmaf(d, d, -d2); /* d^2 = d2 + d2e exactly */
    tail = d * d2 * (KG_C(-1.6666667e-01) + d2 * (KG_C(8.3333333e-03) - d2 * KG_C(1.9841270e-04)));
    sd = KG_P(ff_fast)(d, tail);
    tail = d2 * d2 * (KG_C(4.1666667e-02) - d2 * (KG_C(1.3888889e-03) - d2 * KG_C(2.4801587e-05)));
    cd = KG_P(ff_fast)(KG_C(1.0), KG_C(-0.5) * d2); /* 0.5 d2 <= 2e-3 */
    cd = KG_P(ff_fast)(cd.hi, cd.lo + (tail - KG_C(0.5) * d2e));
    C.hi = KG_P(ff_eighths)[j][0];
    C.lo = KG_P(ff_eighths)[j][1];
    S.hi = KG_P(ff_eighths)[j][2];
    S.lo = KG_P(ff_eighths)[j][3];
    *c = KG_P(ff_add)(KG_P(ff_mul)(C, cd), KG_P(ff_neg)(KG_P(ff_mul)(S, sd)));
    *s = KG_P(ff_add)(KG_P(ff_mul)(S, cd), KG_P(ff_mul)(C, sd));
    if (x < KG_C(0.0)) {
        *s = KG_P(ff_neg)(*s);
    }
    return 1;
}

/* (c, s) / |(c, s)| in float-float for |(c, s)| = 1 + O(1e-6): cos and sin of the angle
 * atan2(s, c), within 4 u^2. c^2 + s^2 - 1 exactly enough (fmaf), then the factor
 * 1 - g / 2 + 3 g^2 / 8 (g^3 below 1e-18). */
static void KG_P(ff_unit)(kg_real c, kg_real s, KG_P(ff) *cn, KG_P(ff) *sn)
{
    const kg_real c2 = c * c, s2 = s * s;
    const KG_P(ff) n = KG_P(ff_two_sum)(c2, s2);
    const kg_real g = ((n.hi - KG_C(1.0)) + n.lo) + (fmaf(c, c, -c2) + fmaf(s, s, -s2));
    const kg_real f = g * (KG_C(-0.5) + KG_C(0.375) * g); /* the factor minus 1 */
    *cn = KG_P(ff_fast)(c, c * f);
    *sn = KG_P(ff_fast)(s, s * f);
}

static KG_FF_INLINE KG_P(ff) KG_P(ff_const)(const kg_real v[2])
{
    KG_P(ff) r;
    r.hi = v[0];
    r.lo = v[1];
    return r;
}

/* D_ij (pairs 12, 13, 23) at theta_i1 (cos1, sin1 of the encoder readings from
 * ff_cos_sin; the physical angle adds o_i) and theta_i2 (cos2, sin2 from ff_unit),
 * rounded to float from float-float: rho_i = r_b,i + l_1,i cos(theta_i1 + o_i) + l_2,i cos theta_i2, z_i the
 * same with sin, D_ij = rho_i^2 + rho_j^2 - 2 k_ij rho_i rho_j + (z_i - z_j)^2 - s_ij
 * (docs/top_fk.md). */
static void KG_P(top_residual_ff)(const KG_P(ff) cos1[3], const KG_P(ff) sin1[3],
                                  const KG_P(ff) cos2[3], const KG_P(ff) sin2[3], kg_real D[3])
{
    static const int pair[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    KG_P(ff) rho[3], z[3];
    int i;
    for (i = 0; i < 3; ++i) {
        KG_P(ff) c2 = cos2[i], s2 = sin2[i], cp = cos1[i], sp = sin1[i], l1, l2;
        if (top_ff_zero_sin[i][0] != KG_C(0.0)) { /* the physical angle theta_i1 + o_i */
            const KG_P(ff) co = KG_P(ff_const)(top_ff_zero_cos[i]);
            const KG_P(ff) so = KG_P(ff_const)(top_ff_zero_sin[i]);
            cp = KG_P(ff_add)(KG_P(ff_mul)(cos1[i], co), KG_P(ff_neg)(KG_P(ff_mul)(sin1[i], so)));
            sp = KG_P(ff_add)(KG_P(ff_mul)(sin1[i], co), KG_P(ff_mul)(cos1[i], so));
        }
        l1 = KG_P(ff_const)(top_ff_l_1[i]);
        l2 = KG_P(ff_const)(top_ff_l_2[i]);
        rho[i] = KG_P(ff_add)(KG_P(ff_const)(top_ff_r_b[i]),
                              KG_P(ff_add)(KG_P(ff_mul)(l1, cp), KG_P(ff_mul)(l2, c2)));
        z[i] = KG_P(ff_add)(KG_P(ff_mul)(l1, sp), KG_P(ff_mul)(l2, s2));
    }
    for (i = 0; i < 3; ++i) {
        const int a = pair[i][0], b = pair[i][1];
        KG_P(ff) k2 = KG_P(ff_const)(top_ff_k[i]), dz, sum;
        k2.hi *= KG_C(-2.0); /* exact */
        k2.lo *= KG_C(-2.0);
        dz = KG_P(ff_add)(z[a], KG_P(ff_neg)(z[b]));
        sum = KG_P(ff_add)(KG_P(ff_mul)(rho[a], rho[a]), KG_P(ff_mul)(rho[b], rho[b]));
        sum = KG_P(ff_add)(sum, KG_P(ff_mul)(k2, KG_P(ff_mul)(rho[a], rho[b])));
        sum = KG_P(ff_add)(sum, KG_P(ff_mul)(dz, dz));
        sum = KG_P(ff_add)(sum, KG_P(ff_neg)(KG_P(ff_const)(top_ff_s[i])));
        D[i] = sum.hi + sum.lo;
    }
}
#else
#define KG_FF_EXACT 0
#endif
