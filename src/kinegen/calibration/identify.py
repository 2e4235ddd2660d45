"""Identifiability of the calibration parameters from the scaled identification Jacobian.

The Jacobian's columns are scaled to the parameters' units (1 mm, or 1 / L_C rad for
angles, see ``model.L_C``); its rows are tool residuals in mm (axis rows times L_C).
With singular values sigma_1 >= ... >= sigma_L of the M x L scaled Jacobian:

- rank: the number of sigma_i > rcond * sigma_1;
- condition number: sigma_1 / sigma_rank (of the identifiable part);
- O1 = (sigma_1 ... sigma_L)^(1/L) / sqrt(M) (Borm and Menq), over the identifiable part;
- O4 = sigma_min^2 / sigma_max (Nahvi and Hollerbach's noise amplification index);
- the right singular vectors of the negligible sigma_i span the parameter combinations
  these measurements cannot see; each is named by its largest components.
"""

from __future__ import annotations

import numpy as np

RCOND = 1e-6


def svd_metrics(js: np.ndarray, rcond: float = RCOND) -> dict:
    """Identifiability figures of a scaled Jacobian (M x L)."""
    m_rows, n = js.shape
    if m_rows == 0:
        raise ValueError("no measurement rows")
    _, s, vt = np.linalg.svd(js, full_matrices=True)
    s_full = np.zeros(n)
    s_full[: s.size] = s
    smax = s_full[0] if s_full.size else 0.0
    rank = int(np.sum(s_full > rcond * smax)) if smax > 0 else 0
    ident = s_full[:rank]
    return {
        "rows": int(m_rows),
        "parameters": int(n),
        "rank": rank,
        "singular_values": s_full.tolist(),
        "condition_number": float(ident[0] / ident[-1]) if rank else float("inf"),
        "O1": float(np.exp(np.mean(np.log(ident))) / np.sqrt(m_rows)) if rank else 0.0,
        "O4": float(ident[-1] ** 2 / ident[0]) if rank else 0.0,
        "O1_all": float(np.exp(np.mean(np.log(np.maximum(s_full, 1e-300)))) / np.sqrt(m_rows))
        if rank == n
        else 0.0,
        "identifiable_basis": vt[:rank].T,  # (n, rank)
        "null_basis": vt[rank:].T,  # (n, n - rank)
    }


def describe_null(null_basis: np.ndarray, names: list[str], floor: float = 0.05) -> list[dict]:
    """The unidentifiable combinations, each as {name: coefficient} (scaled units).

    The null space is rotated to a reduced row echelon form first, so that a combination
    that involves few parameters shows as such (a basis from the SVD mixes them).
    """
    if null_basis.shape[1] == 0:
        return []
    import scipy.linalg

    # QR with column pivoting on the transposed basis picks the parameters that carry
    # the null space; solving for them expresses each combination in those pivots.
    _, _, piv = scipy.linalg.qr(null_basis.T, pivoting=True)
    k = null_basis.shape[1]
    lead = null_basis[piv[:k]]  # (k, k)
    combos = null_basis @ np.linalg.solve(lead, np.eye(k))  # column j: 1 at pivot j
    out = []
    for j in range(k):
        v = combos[:, j] / np.linalg.norm(combos[:, j])
        order = np.argsort(-np.abs(v))
        terms = {names[i]: float(v[i]) for i in order if abs(v[i]) >= floor}
        out.append({"terms": terms, "text": combination_text(terms)})
    return out


def combination_text(terms: dict) -> str:
    parts = []
    for name, c in terms.items():
        sign = "-" if c < 0 else "+"
        parts.append(f"{sign} {abs(c):.3f} {name}")
    text = " ".join(parts)
    return text[2:] if text.startswith("+ ") else text
