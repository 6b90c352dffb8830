"""Dense linear algebra of RABBIT's 2..11-dimensional systems at the cost of their arithmetic.

At these sizes numpy's general entry points cost more than the work: ``np.linalg.solve`` on a
7x7 system takes ~6 us, of which LAPACK's dgesv is under 2 (the rest: type and shape checks, the
result's wrapping, an error-state context); ``np.triu(M) + np.triu(M, 1).T`` takes ~14 us for
what is a copy of 21 numbers. The plant solves several such systems at every touchdown and
contact change, inside the 1.5 ms period of the real-time bridge.

The functions here give the same bits as those expressions (rabbit_description/test/test_linalg.py checks it):

* :func:`solve` calls the LAPACK gufunc ``np.linalg.solve`` itself calls
  (``numpy.linalg._umath_linalg``), with the operands as given; a singular or non-finite system
  goes to ``np.linalg.solve``, which raises ``LinAlgError`` (or returns the same non-finite
  solution) exactly as before. Float64 operands only (what the plant passes).
* :func:`symmetric_from_upper` fills the lower triangle from the upper one, as CRBA leaves
  ``data.M`` (only its upper triangle is computed).

A numpy without that gufunc (a private module) falls back to ``np.linalg.solve`` throughout.
"""
from __future__ import annotations

import numpy as np

try:
    from numpy.linalg import _umath_linalg as _ul
    _SOLVE, _SOLVE1 = _ul.solve, _ul.solve1
except (ImportError, AttributeError):   # pragma: no cover - numpy without the gufuncs: the public call
    _SOLVE = _SOLVE1 = None

_errstate = np.errstate
_isfinite_all = np.isfinite
_upper: dict = {}   # n -> the strict upper triangle's indices


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with a x = b, bit for bit ``np.linalg.solve(a, b)`` (float64 ``a`` (n, n), ``b`` (n,) or (n, k)).

    Raises:
        numpy.linalg.LinAlgError: ``a`` is singular (raised by ``np.linalg.solve``).
    """
    if _SOLVE is None:   # pragma: no cover
        return np.linalg.solve(a, b)
    with _errstate(invalid="ignore", over="ignore", divide="ignore", under="ignore"):
        x = (_SOLVE1 if b.ndim == 1 else _SOLVE)(a, b, signature="dd->d")
    if not _isfinite_all(x).all():
        return np.linalg.solve(a, b)   # the public call's error (singular) or its same non-finite answer
    return x


def symmetric_from_upper(m: np.ndarray) -> np.ndarray:
    """A new symmetric matrix from the upper triangle of square ``m``: bit for bit
    ``np.triu(m) + np.triu(m, 1).T`` (whose every entry is an upper one plus 0.0)."""
    n = m.shape[0]
    iu = _upper.get(n)
    if iu is None:
        iu = _upper[n] = np.triu_indices(n, 1)
    out = m + 0.0
    out.T[iu] = out[iu]
    return out
