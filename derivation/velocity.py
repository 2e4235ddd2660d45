"""Velocity Jacobians from implicit constraints: x_dot = -(dF/dx)^-1 (dF/dq) q_dot.

The inverse is written with the adjugate over placeholder symbols and the entries are
substituted afterwards, so SymPy never expands a 3x3 inverse of large expressions;
common-subexpression elimination then shares the entries.
"""

import sympy as sp


def implicit_jacobian(fx, fq, tag):
    """(J, det fx, det fq) of x_dot = J q_dot for the constraint F(x, q) = 0."""
    n = fx.shape[0]
    X = sp.Matrix(n, n, lambda i, j: sp.Symbol(f"_{tag}_x{i}{j}"))
    Q = sp.Matrix(n, n, lambda i, j: sp.Symbol(f"_{tag}_q{i}{j}"))
    det_x = X.det(method="berkowitz")
    jac = -(X.adjugate() * Q) / det_x
    back = {X[i, j]: fx[i, j] for i in range(n) for j in range(n)}
    back.update({Q[i, j]: fq[i, j] for i in range(n) for j in range(n)})
    return jac.xreplace(back), det_x.xreplace(back), Q.det(method="berkowitz").xreplace(back)


def determinant(matrix, tag):
    """det(matrix) by the Berkowitz formula over placeholder entries, then substituted.

    Expanding the determinant of large entries is what makes SymPy slow and the
    generated code long; the placeholder form keeps one product per permutation.
    """
    n = matrix.shape[0]
    X = sp.Matrix(n, n, lambda i, j: sp.Symbol(f"_{tag}_m{i}{j}"))
    back = {X[i, j]: matrix[i, j] for i in range(n) for j in range(n)}
    return X.det(method="berkowitz").xreplace(back)
