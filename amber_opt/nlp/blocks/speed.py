"""The gait's average speed as a parameter (not in the paper, which leaves speed free: a gait
library needs it named)."""
from __future__ import annotations

import numpy as np

from .base import Block


class Speed(Block):
    """One row: the step's average speed ``d / T`` within ``[speed - speed_tol, speed + speed_tol]``
    (m/s), an equality when ``speed_tol`` is 0.

    ``d`` is the COM travel over the step (Eq. 8's variable) and ``T = sum_n dt_n (M_n - 1) / 2``
    the step time (dt_n spans two node spacings of domain n, M_n its nodes). With identical legs
    the COM travel equals the hip's, so this is ``GaitResult.speed`` (step length over step time).
    The ratio keeps it one row whose bounds are the band itself; its derivatives are
    ``1 / T`` in d and ``-d / T^2 (M_n - 1) / 2`` in dt_n."""

    name = "speed"
    equation = "speed"
    rows = 1

    def __init__(self, L, speed: float, tol: float):
        self.L = L
        self.w = np.array([(M - 1) / 2 for M in L.nodes], float)
        self.jr = np.zeros(1 + len(L.dt_idx), int)
        self.jc = np.r_[L.d_idx, L.dt_idx].astype(int)
        self.cl = np.array([speed - tol])
        self.cu = np.array([speed + tol])

    def _d_T(self, x):
        return x[self.L.d_idx], float(self.w @ x[self.L.dt_idx])

    def values(self, E):
        d, T = self._d_T(E.x)
        return np.array([d / T])

    def jac(self, E):
        d, T = self._d_T(E.x)
        return np.r_[1.0 / T, -d / T ** 2 * self.w]
