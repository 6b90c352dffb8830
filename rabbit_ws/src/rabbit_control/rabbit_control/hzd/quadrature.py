"""Chebyshev–Lobatto grids on [0, 1]: cumulative integrals and interpolation as matrices.

The zero-dynamics integrands (I m g x_c, I/sigma, |u*|^2/theta_dot) are smooth in
theta, so a Chebyshev grid of a few tens of points integrates them to near machine
precision (Clenshaw–Curtis); both end points (theta_plus, theta_minus) are nodes.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev as cheb


@dataclass(frozen=True)
class ChebyshevGrid:
    """n+1 nodes x_j = (1 - cos(pi j / n))/2 in [0, 1], increasing."""

    x: np.ndarray            # (n+1,)
    cumulative: np.ndarray   # (n+1, n+1): (cumulative @ f)_j = int_0^{x_j} f(x) dx
    weights: np.ndarray      # (n+1,): weights @ f = int_0^1 f(x) dx
    to_coefficients: np.ndarray  # (n+1, n+1): Chebyshev coefficients (in t = 2x - 1) of the interpolant

    def interpolation_matrix(self, x_new: np.ndarray) -> np.ndarray:
        """(len(x_new), n+1) matrix taking node values to the interpolant's values at x_new."""
        t = 2.0 * np.asarray(x_new, dtype=float) - 1.0
        return cheb.chebvander(t, self.x.shape[0] - 1) @ self.to_coefficients


@lru_cache(maxsize=8)
def chebyshev_grid(n: int) -> ChebyshevGrid:
    """The grid with ``n`` intervals (n+1 nodes); cached, immutable arrays."""
    if n < 2:
        raise ValueError(f"a Chebyshev grid needs n >= 2 intervals, got {n}")
    j = np.arange(n + 1)
    t = -np.cos(np.pi * j / n)
    x = (t + 1.0) / 2.0
    to_coef = np.linalg.inv(cheb.chebvander(t, n))
    cumulative = np.empty((n + 1, n + 1))
    for i in range(n + 1):
        c = cheb.chebint(to_coef[:, i], lbnd=-1.0, scl=0.5)  # dx = dt / 2
        cumulative[:, i] = cheb.chebval(t, c)
    for arr in (x, cumulative, to_coef):
        arr.setflags(write=False)
    weights = cumulative[-1].copy()
    weights.setflags(write=False)
    return ChebyshevGrid(x=x, cumulative=cumulative, weights=weights, to_coefficients=to_coef)
