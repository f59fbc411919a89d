"""Eqs. 9-11: the power slacks of the cost of transport."""
from __future__ import annotations

import numpy as np

from .base import INF, Block, _grid


# Row scale: typical size 1 (the Block default), not the 20 W of |u v|: measured on
# flat seeds 0-19 (benchmarks/README.md, "Row scaling"), 20 W doubled the iterations.


class PowerSlack(Block):
    """Power slacks for |u_i v_i| (Eqs. 9-11): ``s_i - u_i v_i >= 0`` and
    ``s_i + u_i v_i >= 0`` per actuator per node; at the optimum
    ``s_i = |u_i v_i|`` since the cost is increasing in s."""

    name, equation = "power_slack", "Eqs. 9-11"

    def __init__(self, L, actuated):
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

    def __init__(self, L, actuated):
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

    def values(self, E):
        return (E.s[:, 0::2] - E.s[:, 1::2] - E.u * E.v[:, self.act]).ravel()

    def jac(self, E):
        u, va = E.u, E.v[:, self.act]
        one = np.ones_like(u)
        return np.stack([one, -one, -va, -u], 2).ravel()
