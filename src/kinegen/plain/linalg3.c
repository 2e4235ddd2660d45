/* 3x3 linear algebra: the adjugate solve and the inf-norm of the inverse (the C twin
 * of plain/linalg3.py).
 * The including file defines kg_real, KG_C, KG_FABS, <math.h> (isfinite, INFINITY).
 *
 * C99, no heap, no static mutable state. Inlined by the renderer into the generated
 * kinematics.c (the drop-in stays self-contained); every symbol through KG_P(name)
 * (the library's prefix) and every status or limit code through KG_U(NAME).
 */

/* x = A^-1 b for a row-major 3x3 A by the adjugate (no pivoting needed at this size
 * for well-conditioned A; singular A is caught by the callers' determinant tests).
 * Returns 0 and leaves x untouched when det A is exactly zero or not finite. */
static int KG_P(solve3)(const kg_real A[9], const kg_real b[3], kg_real x[3])
{
    const kg_real c00 = A[4] * A[8] - A[5] * A[7];
    const kg_real c01 = A[5] * A[6] - A[3] * A[8];
    const kg_real c02 = A[3] * A[7] - A[4] * A[6];
    const kg_real det = A[0] * c00 + A[1] * c01 + A[2] * c02;
    kg_real inv;
    if (det == KG_C(0.0) || !isfinite(det)) {
        return 0;
    }
    inv = KG_C(1.0) / det;
    x[0] = inv * (c00 * b[0] + (A[2] * A[7] - A[1] * A[8]) * b[1] + (A[1] * A[5] - A[2] * A[4]) * b[2]);
    x[1] = inv * (c01 * b[0] + (A[0] * A[8] - A[2] * A[6]) * b[1] + (A[2] * A[3] - A[0] * A[5]) * b[2]);
    x[2] = inv * (c02 * b[0] + (A[1] * A[6] - A[0] * A[7]) * b[1] + (A[0] * A[4] - A[1] * A[3]) * b[2]);
    return 1;
}


/* ||A^-1||_inf of a row-major 3x3 A: the largest row sum of |adj A| / |det A|; +inf
 * when A is singular or not finite. */
static kg_real KG_P(inv_norm3)(const kg_real A[9])
{
    const kg_real adj[9] = {
        A[4] * A[8] - A[5] * A[7], A[2] * A[7] - A[1] * A[8], A[1] * A[5] - A[2] * A[4],
        A[5] * A[6] - A[3] * A[8], A[0] * A[8] - A[2] * A[6], A[2] * A[3] - A[0] * A[5],
        A[3] * A[7] - A[4] * A[6], A[1] * A[6] - A[0] * A[7], A[0] * A[4] - A[1] * A[3]};
    const kg_real det = A[0] * adj[0] + A[1] * adj[3] + A[2] * adj[6];
    kg_real worst = KG_C(0.0);
    int r;
    if (det == KG_C(0.0) || !isfinite(det)) {
        return (kg_real)INFINITY;
    }
    for (r = 0; r < 3; ++r) {
        const kg_real s = KG_FABS(adj[3 * r]) + KG_FABS(adj[3 * r + 1]) + KG_FABS(adj[3 * r + 2]);
        worst = s > worst ? s : worst;
    }
    return worst / KG_FABS(det);
}
