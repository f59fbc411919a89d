"""Eqs. 9-11: the power slacks of the cost of transport."""
from __future__ import annotations

import numpy as np

from .base import INF, Block, _grid


# Row scale: typical size 1 (the Block default), not the 20 W of |u v|: measured on
# flat seeds 0-19 (benchmarks/README.md, "Row scaling"), 20 W doubled the iterations.


def _unbound_passive(blk, passive, per):
    """Leave the rows of the ``passive`` actuators without bounds (IPOPT does not see them): a
    passive joint's power is not the cost's, its slacks are fixed at 0 (``variable_bounds``).
    ``per``: rows per (node or point, actuator), actuator-minor."""
    if len(passive):
        free = np.isin((np.arange(blk.rows) // per) % blk.L.nu, passive)
        blk.cl[free], blk.cu[free] = -INF, INF


class PowerSlack(Block):
    """Power slacks for |u_i v_i| (Eqs. 9-11): ``s_i - u_i v_i >= 0`` and
    ``s_i + u_i v_i >= 0`` per actuator per node; at the optimum
    ``s_i = |u_i v_i|`` since the cost is increasing in s."""

    name, equation = "power_slack", "Eqs. 9-11"

    def __init__(self, L, actuated, passive=()):
        self.L, self.act = L, np.asarray(actuated)
        nu = L.nu
        r = np.repeat(np.arange(2 * nu), 3)
        cols = []
        for i in range(nu):
            for sgn in (0, 1):
                cols += [L.sl_s.start + i, L.sl_u.start + i, L.sl_v.start + self.act[i]]
        self.jr, self.jc = _grid(L.node_off, 2 * nu, r, np.array(cols))
        self.rows = L.N * 2 * nu
        self.cl = np.zeros(self.rows)
        self.cu = np.full(self.rows, INF)
        _unbound_passive(self, passive, 2)

    def values(self, E):
        p = E.u * E.v[:, self.act]
        return np.stack([E.s - p, E.s + p], axis=2).ravel()

    def jac(self, E):
        u, va = E.u, E.v[:, self.act]
        one = np.ones_like(u)
        J = np.stack([np.stack([one, -va, -u], 2), np.stack([one, va, u], 2)], 2)  # (N, nu, 2, 3)
        return J.ravel()


class PowerSplit(Block):
    """Power slack split for |u_i v_i| (Eqs. 9-11): ``p+_i - p-_i - u_i v_i = 0``
    per actuator per node, ``p+, p- >= 0``; the cost ``p+ + p-`` makes one of
    them zero at the optimum, so ``p+ + p- = |u_i v_i|``."""

    name, equation = "power_split", "Eqs. 9-11"

    def __init__(self, L, actuated, passive=()):
        self.L, self.act = L, np.asarray(actuated)
        nu = L.nu
        r = np.repeat(np.arange(nu), 4)
        cols = []
        for i in range(nu):
            cols += [L.sl_s.start + 2 * i, L.sl_s.start + 2 * i + 1, L.sl_u.start + i, L.sl_v.start + self.act[i]]
        self.jr, self.jc = _grid(L.node_off, nu, r, np.array(cols))
        self.rows = L.N * nu
        self.cl = np.zeros(self.rows)
        self.cu = np.zeros(self.rows)
        _unbound_passive(self, passive, 1)

    def values(self, E):
        return (E.s[:, 0::2] - E.s[:, 1::2] - E.u * E.v[:, self.act]).ravel()

    def jac(self, E):
        u, va = E.u, E.v[:, self.act]
        one = np.ones_like(u)
        return np.stack([one, -one, -va, -u], 2).ravel()


class BetweenNodePower(Block):
    """The power of Eqs. 9-11 between the nodes, where the cost's quadrature
    (``Settings.power_subintervals``) has points other than the nodes: at each
    such fraction s of an interval (k-1, k, k+1) of length ``dt_n``, per actuator,
    ``p+ - p- - u_i(s) v_i(s) = 0`` ("split") or ``s -+ u_i(s) v_i(s) >= 0``
    ("abs"), with ``u(s)`` the quadratic through the interval's three nodes and
    ``v(s)`` the cubic Hermite through (v, a) at its knots: the motion the
    collocation of Eq. 3 describes, so the cost sees the work done between nodes.

    Rows: interval-major, then point, actuator (and the two "abs" rows)."""

    name, equation = "between_node_power", "Eqs. 9-11 (between nodes)"

    def __init__(self, L, actuated, fractions, passive=()):
        from ...hermite_simpson import hermite_weights, quadratic_weights
        self.L, self.act = L, np.asarray(actuated)
        self.f = np.asarray(fractions, float)
        E, nu, ps = len(self.f), L.nu, L.power_slacks
        self.split = ps == 2
        self.wu = np.stack(quadratic_weights(self.f), axis=1)          # (E, 3)
        self.wv = np.stack(hermite_weights(self.f), axis=1)            # (E, 4): v0, h a0, v1, h a1
        I = len(L.int_off)
        nodes = L.int_nodes                                             # (I, 3)
        off = L.node_off[nodes]                                         # (I, 3)
        dtc = L.dt_idx[L.int_domain]                                    # (I,)
        sl = L.interval_idx()                                           # (I, E, nu, ps)
        u0, v0, a0 = L.sl_u.start, L.sl_v.start, L.sl_a.start
        per = 2 if not self.split else 1                                # rows per (point, actuator)
        self.rows = I * E * nu * per
        i = np.arange(nu)
        ia = self.act
        # columns per (interval, point, actuator): slacks, u0 um u1, v0 v1, a0 a1, dt
        cols = [sl[..., j] for j in range(ps)]
        cols += [np.broadcast_to((off[:, j, None] + u0 + i[None, :])[:, None, :], (I, E, nu)) for j in range(3)]
        cols += [np.broadcast_to((off[:, j, None] + v0 + ia[None, :])[:, None, :], (I, E, nu)) for j in (0, 2)]
        cols += [np.broadcast_to((off[:, j, None] + a0 + ia[None, :])[:, None, :], (I, E, nu)) for j in (0, 2)]
        cols.append(np.broadcast_to(dtc[:, None, None], (I, E, nu)))
        C = np.stack(cols, axis=-1)                                     # (I, E, nu, K)
        K = C.shape[-1]
        if self.split:
            R = np.broadcast_to(np.arange(I * E * nu).reshape(I, E, nu, 1), C.shape)
            self.jr, self.jc = R.ravel(), C.ravel()
        else:  # two rows per (point, actuator), the same columns
            base = np.arange(I * E * nu).reshape(I, E, nu, 1, 1) * 2 + np.arange(2).reshape(1, 1, 1, 2, 1)
            R = np.broadcast_to(base, (I, E, nu, 2, K))
            self.jr = R.ravel()
            self.jc = np.broadcast_to(C[:, :, :, None, :], (I, E, nu, 2, K)).ravel()
        if self.split:
            self.cl, self.cu = np.zeros(self.rows), np.zeros(self.rows)
        else:
            self.cl, self.cu = np.zeros(self.rows), np.full(self.rows, INF)
        _unbound_passive(self, passive, per)

    def _parts(self, E):
        L = self.L
        t = L.int_nodes
        U = E.u[t]                                                      # (I, 3, nu)
        Va = E.v[:, self.act][t]                                        # (I, 3, nu)
        Aa = E.a[:, self.act][t]
        h = E.x[L.dt_idx[L.int_domain]]                                 # (I,)
        S = E.x[L.interval_idx()]                                       # (I, E, nu, ps)
        Us = np.einsum("ej,ijn->ien", self.wu, U)                       # (I, E, nu)
        w = self.wv
        hA0, hA1 = h[:, None] * Aa[:, 0], h[:, None] * Aa[:, 2]
        Vs = (w[None, :, 0, None] * Va[:, None, 0] + w[None, :, 1, None] * hA0[:, None]
              + w[None, :, 2, None] * Va[:, None, 2] + w[None, :, 3, None] * hA1[:, None])
        return U, Va, Aa, h, S, Us, Vs

    def values(self, E):
        *_, S, Us, Vs = self._parts(E)
        p = Us * Vs
        if self.split:
            return (S[..., 0] - S[..., 1] - p).ravel()
        return np.stack([S[..., 0] - p, S[..., 0] + p], axis=3).ravel()

    def jac(self, E):
        U, Va, Aa, h, S, Us, Vs = self._parts(E)
        w = self.wv
        one = np.ones_like(Us)
        # d p / d (u0, um, u1) = w_u Vs; d p / d (v0, v1) = Us w_v; d p / d (a0, a1) = Us h w_v; d p / d dt
        dpu = [self.wu[None, :, j, None] * Vs for j in range(3)]
        dpv = [Us * w[None, :, 0, None], Us * w[None, :, 2, None]]
        dpa = [Us * w[None, :, 1, None] * h[:, None, None], Us * w[None, :, 3, None] * h[:, None, None]]
        dpt = Us * (w[None, :, 1, None] * Aa[:, None, 0] + w[None, :, 3, None] * Aa[:, None, 2])
        dp = np.stack(dpu + dpv + dpa + [dpt], axis=-1)                 # (I, E, nu, 8)
        if self.split:
            J = np.concatenate([one[..., None], -one[..., None], -dp], axis=-1)
            return J.ravel()
        J = np.stack([np.concatenate([one[..., None], -dp], axis=-1),
                      np.concatenate([one[..., None], dp], axis=-1)], axis=3)
        return J.ravel()


class BetweenNodeTorque(Block):
    """The torque bound between the nodes: ``|u_i(s)| <= u_max,i`` at the cost's between-node
    points s of every interval, on the quadratic through the interval's three nodes (at the
    nodes the bound is the variables'; between them the quadratic may overshoot it).
    Rows (interval, point, actuator)."""

    name, equation = "between_node_torque", "torque bound (between nodes)"

    def __init__(self, L, umax, fractions):
        from ...hermite_simpson import quadratic_weights
        self.L = L
        self.f = np.asarray(fractions, float)
        E_, nu, I = len(self.f), L.nu, len(L.int_off)
        self.Lq = np.stack(quadratic_weights(self.f), axis=1)              # (E, 3)
        off = L.node_off[L.int_nodes]
        R = np.arange(I * E_ * nu).reshape(I, E_, nu)
        rows, cols, vals = [], [], []
        for j in range(3):
            rows.append(R)
            cols.append(np.broadcast_to((off[:, j, None] + L.sl_u.start + np.arange(nu))[:, None, :], R.shape))
            vals.append(np.broadcast_to(self.Lq[None, :, j, None], R.shape))
        self.jr = np.concatenate([r.ravel() for r in rows])
        self.jc = np.concatenate([c.ravel() for c in cols])
        self._vals = np.concatenate([v.ravel() for v in vals])
        self.rows = R.size
        u = np.broadcast_to(np.asarray(umax, float), R.shape).ravel()
        self.cl, self.cu = -u.copy(), u.copy()

    def scale(self, weight):
        return np.full(self.rows, 20.0)

    def values(self, E):
        return np.einsum("ej,ijn->ien", self.Lq, E.u[self.L.int_nodes]).ravel()

    def jac(self, E):
        return self._vals
