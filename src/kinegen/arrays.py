"""Checks at the entry of every public NumPy function (the generated modules use these).

A careless caller gets an error naming the function, the argument and the expected
shape instead of an IndexError deep inside, a silently dropped imaginary part or an
ignored mask. Shapes are (..., n): any leading batch dimensions, n values per row.
"""

import numpy

__all__ = ["ArrayInputError", "rows"]


class ArrayInputError(ValueError):
    """An argument of the wrong type, dtype or shape, or non-finite where no status can say so."""


def _describe(x):
    if x is None:
        return "None"
    if isinstance(x, numpy.ndarray):
        return f"an array of shape {x.shape} and dtype {x.dtype}"
    return f"{type(x).__name__} {x!r:.60}"


def rows(x, name, n, function, finite=False, optional=False):
    """``x`` as a float64 array of shape (..., n), or ArrayInputError.

    Accepted: numbers of a real dtype (bool, int, float) in an array or nested
    sequences, at least 1-D with n values in the last dimension (a (0, n) batch is
    fine). Refused: None (unless ``optional``, then None is returned), complex, object,
    string and masked arrays, 0-d input, the wrong last dimension; with ``finite``
    also NaN or Inf (for functions that have no status to report a bad row with).
    """
    expected = f"{function}: {name} must be an array of shape (..., {n}) (mm, rad)"
    if x is None:
        if optional:
            return None
        raise ArrayInputError(f"{expected}, got None")
    if isinstance(x, numpy.ma.MaskedArray):
        raise ArrayInputError(
            f"{expected}, got a masked array (masks are not honoured: drop or fill the "
            "masked rows first)"
        )
    try:
        a = numpy.asarray(x)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise ArrayInputError(f"{expected}, got {_describe(x)} ({exc})") from None
    if a.dtype.kind not in "biuf":
        what = {"c": "complex", "O": "object", "U": "string", "S": "bytes"}.get(a.dtype.kind)
        raise ArrayInputError(f"{expected} of real numbers, got {what or a.dtype} values")
    if a.ndim == 0 or a.shape[-1] != n:
        raise ArrayInputError(f"{expected}, got shape {a.shape}")
    a = a.astype(numpy.float64, copy=False)
    if finite:
        bad = ~numpy.isfinite(a).all(-1)
        if bad.any():
            row = numpy.argwhere(bad)[0]
            where = f"row {tuple(int(i) for i in row)}" if a.ndim > 1 else "its value"
            raise ArrayInputError(f"{function}: {name}: {where} is not finite (NaN or Inf)")
    return a
