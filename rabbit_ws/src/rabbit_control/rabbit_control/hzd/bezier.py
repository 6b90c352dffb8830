"""Bézier polynomials of degree M and their derivatives in s in [0, 1].

    b(s) = sum_k alpha_k * M! / (k! (M-k)!) * s^k (1-s)^(M-k)

End-point facts used by the impact-invariance construction (Westervelt et al. 2003):
b(0) = alpha_0, b(1) = alpha_M, b'(0) = M (alpha_1 - alpha_0), b'(1) = M (alpha_M - alpha_{M-1}).
``alpha`` may be (M+1,) or (n_outputs, M+1); values come back with the leading shape.
``s`` may be a scalar or a 1-D array of N values; for an array the result gains a last
axis of length N (shape (N,) or (n_outputs, N)).
"""
from __future__ import annotations

from math import comb

import numpy as np


def _basis(M: int, s) -> np.ndarray:
    """Bernstein basis: (M+1,) for a scalar s, (M+1, N) for an array of N values."""
    k = np.arange(M + 1)
    binom = np.array([comb(M, i) for i in k], dtype=float)
    if np.ndim(s) == 0:
        return binom * s**k * (1.0 - s) ** (M - k)
    sv = np.asarray(s, dtype=float)[None, :]
    kk = k[:, None]
    return binom[:, None] * sv**kk * (1.0 - sv) ** (M - kk)


def bezier(alpha: np.ndarray, s) -> np.ndarray:
    """b(s)."""
    alpha = np.asarray(alpha, dtype=float)
    M = alpha.shape[-1] - 1
    return alpha @ _basis(M, s)


def bezier_derivative(alpha: np.ndarray, s, order: int = 1) -> np.ndarray:
    """d^order b / ds^order at s (a Bézier polynomial of degree M - order)."""
    a = np.asarray(alpha, dtype=float)
    for _ in range(order):
        M = a.shape[-1] - 1
        if M == 0:
            return np.zeros(a.shape[:-1] + np.shape(s))
        a = M * np.diff(a, axis=-1)
    return bezier(a, s)


def bezier_all(alpha: np.ndarray, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(b, b', b'') at s in one call (the controller's per-cycle need)."""
    return bezier(alpha, s), bezier_derivative(alpha, s, 1), bezier_derivative(alpha, s, 2)
