"""The cost of transport (Eqs. 9-11) on the free vector.

``J = sum_n dt_n (sum_k c_k sum_i s_{k,i} + sum_intervals sum_j W_j sum_i s_{j,i})``:
the integral of the power slacks of Eq. 9 (``s = |u v|`` at an optimum) by
composite Simpson on ``Settings.power_subintervals`` sub-intervals of every
node interval, the nodes weighted by c_k and the between-node points j of each
interval (:class:`~amber_opt.nlp.blocks.power.BetweenNodePower`) by W_j; with 2
sub-intervals there are no such points and this is Eq. 10, Simpson's rule on
the nodes. ``COT = J / (m g d)`` with d the COM travel over the step (Eq. 11).

With the setting ``cost_impacts`` (not the paper's Eq. 11; a hypothesis about
its numbers), the kinetic energy the strikes dissipate is added to J
(:class:`ImpactLoss`): ``COT = (J + sum_strikes dK) / (m g d)``.
"""
from __future__ import annotations

import numpy as np

from ..hermite_simpson import between_points, simpson_factors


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

    def __init__(self, L, weight, impacts=None, sub: int = 2):
        self.L, self.weight = L, float(weight)
        self.sub = sub
        self.c = simpson_factors(L.nodes, sub)     # (N,) factors c_k of the nodes
        self.W = between_points(sub)[1]            # (E,) weights of the between-node points
        self.impacts = impacts

    def _parts(self, x):
        L = self.L
        S = L.node_view(x)[:, L.sl_s].sum(axis=1)   # sum_i s_{k,i}
        dt = x[L.dt_idx][L.node_domain]
        Sb = x[L.interval_idx()].sum(axis=(2, 3)) if len(self.W) else None   # (I, E)
        return S, dt, Sb

    def _energy(self, x, S, dt, Sb) -> float:
        e = float(np.sum(self.c * dt * S))
        if Sb is not None:
            e += float(np.sum(x[self.L.dt_idx[self.L.int_domain]][:, None] * self.W[None, :] * Sb))
        return e

    def energy(self, x) -> float:
        """Eqs. 9-10: the integral of the power slacks by the cost's quadrature (J)."""
        x = np.asarray(x, float)
        return self._energy(x, *self._parts(x))

    def value(self, x) -> float:
        x = np.asarray(x, float)
        extra = self.impacts.value(x) if self.impacts is not None else 0.0
        return (self.energy(x) + extra) / (self.weight * x[self.L.d_idx])

    def gradient(self, x) -> np.ndarray:
        x = np.asarray(x, float)
        L = self.L
        S, dt, Sb = self._parts(x)
        mgd = self.weight * x[L.d_idx]
        g = np.zeros(L.n)
        g[L.idx(L.sl_s)] = (self.c * dt / mgd)[:, None]
        for n, nodes in enumerate(L.domain_nodes):
            g[L.dt_idx[n]] = np.sum(self.c[nodes] * S[nodes]) / mgd
        if Sb is not None:
            h = x[L.dt_idx[L.int_domain]]
            g[L.interval_idx()] = (h[:, None] * self.W[None, :] / mgd)[:, :, None, None]
            np.add.at(g, L.dt_idx[L.int_domain], (Sb @ self.W) / mgd)
        E = self._energy(x, S, dt, Sb)
        if self.impacts is not None:
            dK, dK_dx = self.impacts.value_and_gradient(x)
            E += dK
            g += dK_dx / mgd
        g[L.d_idx] = -E / (mgd * x[L.d_idx])
        return g


class Smoothing:
    """A roughness penalty: ``w sum (y_k - 2 y_{k+1} + y_{k+2})^2 / y_scale^2`` over every
    three consecutive nodes of every domain and every entry y of the chosen node fields
    (``u`` over the torque bound, ``lam`` over the body weight, ``a`` over the acceleration bound).

    Why: the cost of transport is flat in many directions (how the load of a flat foot
    splits between heel and toe, how a torque that does no work runs), and along them
    the solver leaves whatever the initial guess had: torques, forces and accelerations
    that zigzag from node to node. The nodes do not show it, the motion between them
    does (its dynamics do not hold there). A small penalty on the second differences
    picks the smoothest of the near-optimal gaits. Not in the paper; its weight is
    ``Settings.smoothing``, and ``GaitResult.cot`` stays Eq. 11's."""

    def __init__(self, L, weight, scales: dict, fields=("u", "lam", "a")):
        import scipy.sparse as sp
        self.L, self.w = L, float(weight)
        rows, cols, vals, r = [], [], [], 0
        sl = dict(u=L.sl_u, lam=L.sl_lam, a=L.sl_a)
        for f in fields:
            s = sl[f]
            width = s.stop - s.start
            for nodes in L.domain_nodes:
                for k in range(len(nodes) - 2):
                    for j in range(width):
                        for dk, c in ((0, 1.0), (1, -2.0), (2, 1.0)):
                            rows.append(r); cols.append(L.node_off[nodes[k + dk]] + s.start + j)
                            vals.append(c / scales[f])
                        r += 1
        self.D = sp.csr_matrix((vals, (rows, cols)), shape=(r, L.n))
        self.DtD = (self.D.T @ self.D).tocsr()

    def value(self, x) -> float:
        y = self.D @ np.asarray(x, float)
        return self.w * float(y @ y)

    def gradient(self, x) -> np.ndarray:
        return 2.0 * self.w * (self.DtD @ np.asarray(x, float))
