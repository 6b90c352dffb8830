"""Joint velocities from sampled positions: a fixed-lag least-squares slope.

RABBIT measures no velocity (seed, "Sensors": "velocity must be calculated from
position"). Over the last m samples x_{k-m+1} .. x_k (period T) the driver fits a
straight line by least squares and takes its slope:

    v_k = sum_j w_j x_{k-m+1+j},   w_j = (j - (m-1)/2) / (T sum_i (i - (m-1)/2)^2)

(a first-order Savitzky-Golay derivative). Facts that follow, used by the tests:
- a ramp (constant velocity) is differentiated exactly, with no lag;
- for constant acceleration the estimate equals the true velocity (m-1)/2 samples ago
  exactly: the filter's delay is (m-1)/2 cycles, 3 cycles = 4.5 ms for m = 7;
- white position noise of standard deviation s gives velocity noise (standard deviation)
  s sqrt(12 / (m (m^2 - 1))) / T; for encoder quantisation (s = q/sqrt(12)), m = 7 and
  T = 1.5 ms that is 0.055 q/T (0.028 rad/s for q = 2 pi/8192), against 0.41 q/T
  (0.21 rad/s) for a backward difference (m = 2);
- a sinusoid of angular frequency w is delayed by (m-1)/2 T and scaled by the gain
  G = sum_j c_j sin(w T c_j) / (w T sum_j c_j^2), c_j = j - (m-1)/2 (0.997 at 6 Hz, m = 7).
After a reset (start, or a gap in the samples) the fit runs over the samples
available, m growing from 1 to the window; ``push`` reports NaN below ``min_samples``.
"""
from __future__ import annotations

import numpy as np


class FixedLagSlope:
    """The least-squares slope of the last ``window`` samples of ``n`` channels."""

    def __init__(self, n_channels: int, window: int, min_samples: int, period_s: float) -> None:
        if not 2 <= min_samples <= window:
            raise ValueError(f"need 2 <= min_samples ({min_samples}) <= window ({window})")
        self.window = int(window)
        self.min_samples = int(min_samples)
        self.period_s = float(period_s)
        self._buf = np.zeros((self.window, n_channels))
        self._fill = 0
        # weights for every fill level m (index m), each of length m
        self._weights = [np.zeros(0), np.zeros(1)]
        for m in range(2, self.window + 1):
            c = np.arange(m) - (m - 1) / 2.0
            self._weights.append(c / (self.period_s * float(c @ c)))
        self._nan = np.full(n_channels, np.nan)
        self._make_views()

    _VIEWS = ("_dst", "_src", "_newest", "_fits")

    def _make_views(self) -> None:
        """The views of the buffer the per-cycle push works on, made once (the buffer is shifted in place)."""
        self._dst, self._src, self._newest = self._buf[:-1], self._buf[1:], self._buf[-1]
        self._fits = [None] + [(self._weights[m], self._buf[self.window - m:]) for m in range(1, self.window + 1)]

    def __getstate__(self) -> dict:
        # a copy (copy.deepcopy, pickle) would turn the views into arrays of their own: rebuilt instead
        return {k: v for k, v in self.__dict__.items() if k not in self._VIEWS}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._make_views()

    @property
    def samples(self) -> int:
        """Samples in the current fit (1 after a reset, up to ``window``)."""
        return self._fill

    def delay_s(self) -> float:
        """Delay of the current estimate [s]: (m - 1)/2 sample periods."""
        return 0.5 * max(self._fill - 1, 0) * self.period_s

    @staticmethod
    def delay_cycles(window: int) -> float:
        return 0.5 * (window - 1)

    def shift(self, offset, rate) -> None:
        """The history as if the signal had been ``offset`` higher and ``rate`` faster all along: the
        sample j periods back moves by offset - j T rate (the newest row is one period back). Used to
        perturb a state without the slope reading the step as a velocity spike (hzd/closed_loop.py)."""
        n = self._buf.shape[1]
        back = np.arange(self.window, 0, -1, dtype=float)[:, None] * self.period_s
        self._buf[...] += np.asarray(offset)[None, :n] - back * np.asarray(rate)[None, :n]

    def reset(self) -> None:
        self._fill = 0

    def push(self, x: np.ndarray) -> np.ndarray:
        """Add sample x_k; return the slope estimate [unit/s] (NaN below ``min_samples``)."""
        self._dst[...] = self._src
        self._newest[...] = x
        m = self._fill
        if m < self.window:
            m = self._fill = m + 1
        if m < self.min_samples:
            return self._nan.copy()
        w, rows = self._fits[m]
        return w.dot(rows)          # = w @ rows (the same BLAS call, without matmul's dispatch)
