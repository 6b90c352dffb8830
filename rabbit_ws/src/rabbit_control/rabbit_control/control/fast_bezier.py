"""A gait's hd(s) and its s-derivatives for the 667 Hz loop, in the power basis.

``rabbit_control.hzd.bezier`` evaluates the Bernstein form directly (tens of
microseconds a call in Python). The controller converts each gait once to
power-basis coefficients,

    b(s) = sum_k alpha_k C(M,k) s^k (1-s)^(M-k) = sum_j a_j s^j,
    a_j  = sum_{k<=j} alpha_k C(M,k) C(M-k, j-k) (-1)^(j-k),

and per cycle needs one vector of powers of s and three small matrix-vector products
(the derivatives' coefficients are precomputed too). A test checks it against
``hzd.bezier`` and ``Gait.desired``.
"""
from __future__ import annotations

from math import comb

import numpy as np


class PowerBasisCurves:
    """(b, db/ds, d2b/ds2) of Bézier curves with coefficients ``alpha`` (n, M+1) at one s."""

    def __init__(self, alpha: np.ndarray) -> None:
        alpha = np.atleast_2d(np.asarray(alpha, dtype=float))
        M = alpha.shape[1] - 1
        if M < 2:
            raise ValueError(f"need degree >= 2, got {M}")
        T = np.zeros((M + 1, M + 1))          # a = alpha @ T
        for k in range(M + 1):
            for j in range(k, M + 1):
                T[k, j] = comb(M, k) * comb(M - k, j - k) * (-1) ** (j - k)
        a = alpha @ T
        j = np.arange(M + 1)
        self.degree = M
        self._a0 = a
        self._a1 = a[:, 1:] * j[1:]                      # coefficients of b' on s^0..s^(M-1)
        self._a2 = a[:, 2:] * (j[2:] * (j[2:] - 1))      # of b'' on s^0..s^(M-2)
        self._j = j

    def evaluate(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        M = self.degree
        pw = s ** self._j
        return self._a0 @ pw, self._a1 @ pw[:M], self._a2 @ pw[:M - 1]
