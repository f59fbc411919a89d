"""The cost of transport (Eqs. 9-11) on the free vector.

``J = sum_n sum_k c_k dt_n sum_i s_{k,i}`` (Simpson's rule, Eq. 10, on the
power slacks of Eq. 9: ``s = |u v|`` at an optimum), and ``COT = J / (m g d)``
with d the COM travel over the step (Eq. 11).
"""
from __future__ import annotations

import numpy as np

from ..hermite_simpson import simpson_factors


class CostOfTransport:
    """Eq. 11 and its gradient. ``L`` Layout, ``weight`` m g (N)."""

    def __init__(self, L, weight):
        self.L, self.weight = L, float(weight)
        self.c = simpson_factors(L.nodes)          # (N,) Simpson factors c_k

    def _parts(self, x):
        L = self.L
        S = L.node_view(x)[:, L.sl_s].sum(axis=1)   # sum_i s_{k,i}
        dt = x[L.dt_idx][L.node_domain]
        return S, dt

    def energy(self, x) -> float:
        """Eqs. 9-10: Simpson integral of the power slacks (J)."""
        S, dt = self._parts(np.asarray(x, float))
        return float(np.sum(self.c * dt * S))

    def value(self, x) -> float:
        x = np.asarray(x, float)
        return self.energy(x) / (self.weight * x[self.L.d_idx])

    def gradient(self, x) -> np.ndarray:
        x = np.asarray(x, float)
        L = self.L
        S, dt = self._parts(x)
        mgd = self.weight * x[L.d_idx]
        g = np.zeros(L.n)
        g[L.idx(L.sl_s)] = (self.c * dt / mgd)[:, None]
        for n, nodes in enumerate(L.domain_nodes):
            g[L.dt_idx[n]] = np.sum(self.c[nodes] * S[nodes]) / mgd
        g[L.d_idx] = -float(np.sum(self.c * dt * S)) / (mgd * x[L.d_idx])
        return g
