"""The cost of transport (Eqs. 9-11) on the free vector.

``J = sum_n sum_k c_k dt_n sum_i s_{k,i}`` (Simpson's rule, Eq. 10, on the
power slacks of Eq. 9: ``s = |u v|`` at an optimum), and ``COT = J / (m g d)``
with d the COM travel over the step (Eq. 11).

With the setting ``cost_impacts`` (not the paper's Eq. 11; a hypothesis about
its numbers), the kinetic energy the strikes dissipate is added to J
(:class:`ImpactLoss`): ``COT = (J + sum_strikes dK) / (m g d)``.
"""
from __future__ import annotations

import numpy as np

from ..hermite_simpson import simpson_factors


class ImpactLoss:
    """Kinetic energy dissipated by the strikes: ``dK = sum 1/2 v-^T M(q-) v- - 1/2 v+^T M(q+) v+``
    over every transition with a strike (pre-impact node: the domain's last; post: the next
    domain's first), with its gradient. One Pinocchio call per node: the RNEA derivatives at zero
    velocity and gravity, where ``RNEA(q, 0, w) = M(q) w``, give ``d(M(q) w)/dq`` and ``M(q)``
    (``dtau/da``), and ``d(1/2 v^T M(q) v)/dq = 1/2 (d(M(q) w)/dq)^T v`` at ``w = v``."""

    def __init__(self, L, robot, seq):
        import pinocchio as pin
        self.L = L
        self.model = pin.Model(robot.model)
        self.model.gravity.linear[:] = 0.0
        self.data = self.model.createData()
        self.pairs = [(L.domain_nodes[n][-1], L.domain_nodes[seq.next_domain(n)][0])
                      for n, tr in enumerate(seq.transitions) if tr.impact]

    def value_and_gradient(self, x, gradient: bool = True):
        """(dK in J, d dK / dx (n,) or None)."""
        import pinocchio as pin
        L = self.L
        x = np.asarray(x, float)
        out, grad = 0.0, (np.zeros(L.n) if gradient else None)
        for pre, post in self.pairs:
            for g, sign in ((pre, 1.0), (post, -1.0)):
                o = L.node_off[g]
                sq, sv = slice(o + L.sl_q.start, o + L.sl_q.stop), slice(o + L.sl_v.start, o + L.sl_v.stop)
                v = x[sv]
                dMv_dq, _, M = pin.computeRNEADerivatives(self.model, self.data, x[sq], np.zeros_like(v), v)
                M = np.triu(M) + np.triu(M, 1).T
                Mv = M @ v
                out += sign * 0.5 * float(v @ Mv)
                if gradient:
                    grad[sv] += sign * Mv
                    grad[sq] += sign * 0.5 * (dMv_dq.T @ v)
        return out, grad

    def value(self, x) -> float:
        return self.value_and_gradient(x, gradient=False)[0]


class CostOfTransport:
    """Eq. 11 and its gradient. ``L`` Layout, ``weight`` m g (N); ``impacts``: an
    :class:`ImpactLoss` whose energy is added to Eq. 9's (None: Eq. 11 as the paper)."""

    def __init__(self, L, weight, impacts=None):
        self.L, self.weight = L, float(weight)
        self.c = simpson_factors(L.nodes)          # (N,) Simpson factors c_k
        self.impacts = impacts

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
        extra = self.impacts.value(x) if self.impacts is not None else 0.0
        return (self.energy(x) + extra) / (self.weight * x[self.L.d_idx])

    def gradient(self, x) -> np.ndarray:
        x = np.asarray(x, float)
        L = self.L
        S, dt = self._parts(x)
        mgd = self.weight * x[L.d_idx]
        g = np.zeros(L.n)
        g[L.idx(L.sl_s)] = (self.c * dt / mgd)[:, None]
        for n, nodes in enumerate(L.domain_nodes):
            g[L.dt_idx[n]] = np.sum(self.c[nodes] * S[nodes]) / mgd
        E = float(np.sum(self.c * dt * S))
        if self.impacts is not None:
            dK, dK_dx = self.impacts.value_and_gradient(x)
            E += dK
            g += dK_dx / mgd
        g[L.d_idx] = -E / (mgd * x[L.d_idx])
        return g
