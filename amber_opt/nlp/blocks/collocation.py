"""Eq. 3: Hermite-Simpson collocation."""
from __future__ import annotations

import numpy as np

from .base import Block


class Collocation(Block):
    """Hermite-Simpson separated collocation (Eq. 3) on x = (q, v), xdot = (v, a).

    For every interval (k-1, k, k+1) of domain n, 4 x nv rows::

        q_k - (q_{k+1} + q_{k-1})/2 - dt_n/8 (v_{k-1} - v_{k+1})
        v_k - (v_{k+1} + v_{k-1})/2 - dt_n/8 (a_{k-1} - a_{k+1})
        q_{k+1} - q_{k-1} - dt_n/6 (v_{k-1} + 4 v_k + v_{k+1})
        v_{k+1} - v_{k-1} - dt_n/6 (a_{k-1} + 4 a_k + a_{k+1})
    """

    name, equation = "collocation", "Eq. 3"

    def __init__(self, L):
        self.L = L
        nv = L.nv
        trip, dts = [], []
        for n, nodes in enumerate(L.domain_nodes):
            for k in range(1, len(nodes), 2):
                trip.append((nodes[k - 1], nodes[k], nodes[k + 1]))
                dts.append(L.dt_idx[n])
        self.trip = np.array(trip)
        self.dt_cols = np.array(dts)
        I = len(trip)
        self.rows = I * 4 * nv
        e = np.arange(nv)
        off = L.node_off[self.trip]  # (I, 3)
        q0, v0, a0 = L.sl_q.start, L.sl_v.start, L.sl_a.start
        # per interval: 4 groups (r1q, r1v, r2q, r2v), each with 6 entries per row i
        jr, jc = [], []
        for grp, (x, xd) in enumerate(((q0, v0), (v0, a0), (q0, v0), (v0, a0))):
            rows = np.arange(I)[:, None] * 4 * nv + grp * nv + e[None, :]   # (I, nv)
            if grp < 2:   # r1: x_k, x_{k-1}, x_{k+1}, xd_{k-1}, xd_{k+1}, dt
                cols = [off[:, 1:2] + x + e, off[:, 0:1] + x + e, off[:, 2:3] + x + e,
                        off[:, 0:1] + xd + e, off[:, 2:3] + xd + e]
            else:         # r2: x_{k+1}, x_{k-1}, xd_{k-1}, xd_k, xd_{k+1}, dt
                cols = [off[:, 2:3] + x + e, off[:, 0:1] + x + e, off[:, 0:1] + xd + e,
                        off[:, 1:2] + xd + e, off[:, 2:3] + xd + e]
            cols.append(np.repeat(self.dt_cols[:, None], nv, axis=1))
            for cc in cols:
                jr.append(rows); jc.append(cc)
        # order: group-major then entry then (interval, i); values follow the same order
        self.jr = np.concatenate([r.ravel() for r in jr])
        self.jc = np.concatenate([c.ravel() for c in jc])
        self.cl = np.zeros(self.rows)
        self.cu = np.zeros(self.rows)

    def _parts(self, E):
        X, L = E.X, self.L
        t = self.trip
        dt = E.x[self.dt_cols][:, None]
        q = [X[t[:, j], L.sl_q] for j in range(3)]
        v = [X[t[:, j], L.sl_v] for j in range(3)]
        a = [X[t[:, j], L.sl_a] for j in range(3)]
        return dt, q, v, a

    def values(self, E):
        dt, q, v, a = self._parts(E)
        r1q = q[1] - 0.5 * (q[2] + q[0]) - dt / 8 * (v[0] - v[2])
        r1v = v[1] - 0.5 * (v[2] + v[0]) - dt / 8 * (a[0] - a[2])
        r2q = q[2] - q[0] - dt / 6 * (v[0] + 4 * v[1] + v[2])
        r2v = v[2] - v[0] - dt / 6 * (a[0] + 4 * a[1] + a[2])
        return np.stack([r1q, r1v, r2q, r2v], axis=1).ravel()

    def jac(self, E):
        dt, q, v, a = self._parts(E)
        one = np.ones_like(q[0])
        out = []
        for grp in range(4):
            xd = (v, a)[grp % 2]
            if grp < 2:
                ents = [one, -0.5 * one, -0.5 * one, -dt / 8 * one, dt / 8 * one, -(xd[0] - xd[2]) / 8]
            else:
                ents = [one, -one, -dt / 6 * one, -4 * dt / 6 * one, -dt / 6 * one,
                        -(xd[0] + 4 * xd[1] + xd[2]) / 6]
            out.extend(e.ravel() for e in ents)
        return np.concatenate(out)


#: the largest of |s (s - 1/2) (s - 1)| on [0, 1], times 2/3: how the gap between the
#: interval's two velocity interpolants scales with h (a_{k-1} - 2 a_k + a_{k+1})
DEFECT_FACTOR = 2.0 / 3.0 / (12.0 * np.sqrt(3.0))


class VelocityDefect(Block):
    """The gap between the two velocities of the Hermite-Simpson interpolant
    (Eq. 3), per interval (k-1, k, k+1) and coordinate::

        dt_n (a_{k-1} - 2 a_k + a_{k+1}) / (18 sqrt 3)

    On an interval, q(t) is the cubic through (q, v) at the knots and v(t) the
    cubic through (v, a) at the knots; the collocation makes them agree at the
    three nodes, and between them ``v(t) - dq/dt`` is this value times
    ``s (s - 1/2) (s - 1) / max|s (s - 1/2) (s - 1)|``. Bounded by
    ``+-Settings.velocity_defect_max``: at 0 the velocity interpolation is
    consistent by construction (the acceleration is linear on each interval,
    q a C2 cubic spline through the knots); without the bound, accelerations
    that alternate between knot and midpoint let the motion move between the
    nodes in ways the nodes do not show."""

    name, equation = "velocity_defect", "Eq. 3 (between nodes)"

    def __init__(self, L, bound):
        self.L = L
        nv = L.nv
        trip = L.int_nodes
        self.trip = trip
        self.dt_cols = L.dt_idx[L.int_domain]
        I = len(trip)
        self.rows = I * nv
        e = np.arange(nv)
        off = L.node_off[trip]
        a0 = L.sl_a.start
        rows = np.arange(I)[:, None] * nv + e[None, :]
        cols = [off[:, 0:1] + a0 + e, off[:, 1:2] + a0 + e, off[:, 2:3] + a0 + e,
                np.repeat(self.dt_cols[:, None], nv, axis=1)]
        self.jr = np.concatenate([rows.ravel()] * 4)
        self.jc = np.concatenate([c.ravel() for c in cols])
        self.cl = np.full(self.rows, -float(bound))
        self.cu = np.full(self.rows, float(bound))

    def scale(self, weight):
        """Typical size 0.1 m/s (rad/s)."""
        return np.full(self.rows, 0.1)

    def _parts(self, E):
        t = self.trip
        h = E.x[self.dt_cols][:, None]
        A = [E.a[t[:, j]] for j in range(3)]
        return h, A

    def values(self, E):
        h, A = self._parts(E)
        return (DEFECT_FACTOR * h * (A[0] - 2 * A[1] + A[2])).ravel()

    def jac(self, E):
        h, A = self._parts(E)
        one = np.ones_like(A[0])
        c = DEFECT_FACTOR * h * one
        return np.concatenate([c.ravel(), (-2 * c).ravel(), c.ravel(),
                               (DEFECT_FACTOR * (A[0] - 2 * A[1] + A[2])).ravel()])
