"""Eq. 4: constrained dynamics, and its acceleration-level contact rows."""
from __future__ import annotations

import numpy as np

from .base import INF, Block, _grid


class Dynamics(Block):
    """Constrained dynamics (Eq. 4, first line) at every node::

        rnea(q, v, a) - B u - sum_c J_c(q)^T f_c(lam_c) = 0,
        f_c = lam_n,c n + (lam_x+,c - lam_x-,c) t   (world frame)

    The acceleration-level contact row of Eq. 4 is not imposed (the contact
    is held by the position and velocity rows of Eq. 13, :mod:`.contact`;
    the ``index1`` transcription adds them, :class:`ContactAcceleration`).
    """

    name, equation = "dynamics", "Eq. 4"

    def __init__(self, L, masks):
        self.L = L
        nv = L.nv
        self.masks = masks
        Mq, Mv, Ma, Mu, Ml = masks["dq"], masks["dv"], masks["da"], masks["du"], masks["dlam"]
        rr, cc = [], []
        for M, c0 in ((Mq, L.sl_q.start), (Mv, L.sl_v.start), (Ma, L.sl_a.start),
                      (Mu, L.sl_u.start), (Ml, L.sl_lam.start)):
            r, c = np.nonzero(M)
            rr.append(r); cc.append(c + c0)
        r_loc, c_loc = np.concatenate(rr), np.concatenate(cc)
        self.jr, self.jc = _grid(L.node_off, nv, r_loc, c_loc)
        self.rows = L.N * nv
        self.cl = np.zeros(self.rows)
        self.cu = np.zeros(self.rows)

    def scale(self, weight):
        return np.full(self.rows, 0.1 * weight)

    def values(self, E):
        return E.res.ravel()

    def jac(self, E):
        m = self.masks
        DL = E.dlam.reshape(self.L.N, self.L.nv, -1)
        parts = [E.dq[:, m["dq"]], E.dv[:, m["dv"]], E.da[:, m["da"]],
                 np.broadcast_to(E.du[m["du"]], (self.L.N, int(m["du"].sum()))), DL[:, m["dlam"]]]
        return np.concatenate(parts, axis=1).ravel()



class ContactAcceleration(Block):
    """Acceleration-level contact rows (Eq. 4, second line): ``[t; n]^T (J_c a +
    dJ_c v)`` per point per node, 2 rows. Used by the ``index1`` transcription
    (``= 0`` where active; free otherwise)."""

    name, equation = "contact_acceleration", "Eq. 4 (second line)"

    def __init__(self, L, masks, t, n):
        self.L = L
        nc = L.nc
        self.R = np.stack([t, n])
        self.Maq, self.Mav, self.Mj = masks["dacc_dq"], masks["dacc_dv"], masks["J"]
        rr, cc = [], []
        self._order = []
        for c in range(nc):
            for r in range(2):
                row = 2 * c + r
                qc, vc, ac = (np.nonzero(self.Maq[c])[0], np.nonzero(self.Mav[c])[0], np.nonzero(self.Mj[c])[0])
                rr += [np.full(len(qc), row), np.full(len(vc), row), np.full(len(ac), row)]
                cc += [qc + L.sl_q.start, vc + L.sl_v.start, ac + L.sl_a.start]
                self._order.append((c, r))
        self.jr, self.jc = _grid(L.node_off, 2 * nc, np.concatenate(rr), np.concatenate(cc))
        self.rows = L.N * nc * 2
        self.cl = np.zeros(self.rows)
        self.cu = np.zeros(self.rows)

    def bounds(self, sched, settings):
        """``= 0`` where active, except the tangential row of a flat foot's
        second point (implied by the first's); free elsewhere."""
        lo = np.full(sched.modes.shape + (2,), -INF)
        hi = np.full(sched.modes.shape + (2,), INF)
        act = sched.active
        lo[act], hi[act] = 0.0, 0.0
        fs = sched.flat_second
        lo[fs, 0], hi[fs, 0] = -INF, INF
        return lo.ravel(), hi.ravel()

    def scale(self, weight):
        """Typical size 20 m/s^2 (the accelerations' own scale is 10)."""
        return np.full(self.rows, 20.0)

    def values(self, E):
        return np.einsum("rk,nck->ncr", self.R, E.acc).ravel()

    def jac(self, E):
        DQ = np.einsum("rk,nckv->ncrv", self.R, E.dacc_q)
        DV = np.einsum("rk,nckv->ncrv", self.R, E.dacc_v)
        DA = np.einsum("rk,nckv->ncrv", self.R, E.J)
        parts = []
        for c, r in self._order:
            parts += [DQ[:, c, r][:, self.Maq[c]], DV[:, c, r][:, self.Mav[c]], DA[:, c, r][:, self.Mj[c]]]
        return np.concatenate(parts, axis=1).ravel()


class BetweenNodeDynamics(Block):
    """Eq. 4 between the nodes, on the motion the collocation describes: at fractions s of
    every interval (k-1, k, k+1) of length ``h = dt_n`` (the cost's between-node
    quadrature points)::

        rnea(q(s), v(s), dv/dt(s)) - B u(s) - sum_c J_c(q(s))^T f_c(s)

    with q(s) the cubic Hermite through (q, v) at the knots, v(s) the cubic through
    (v, a) at the knots, u(s) and the forces the quadratics through the three nodes.
    Held to ``|.| <= Settings.dynamics_between_nodes`` (N m; N on the base's x, z): with
    the nodes, five points of every interval where the dynamics hold, so the motion
    between the nodes obeys them too. Rows: (interval, point, coordinate)."""

    name, equation = "between_node_dynamics", "Eq. 4 (between nodes)"

    def __init__(self, L, masks, fractions, band):
        from ...hermite_simpson import hermite_rate_weights, hermite_weights, quadratic_weights
        self.L = L
        nv = L.nv
        self.f = np.asarray(fractions, float)
        E_ = len(self.f)
        I = len(L.int_off)
        self.P = I * E_
        # per sample: its interval's nodes, dt column, the weights at its fraction
        self.trip = np.repeat(L.int_nodes, E_, axis=0)                     # (P, 3)
        self.dt_cols = np.repeat(L.dt_idx[L.int_domain], E_)               # (P,)
        s = np.tile(self.f, I)
        self.H = np.stack(hermite_weights(s), axis=1)                       # (P, 4): x0, h xd0, x1, h xd1
        self.dH = np.stack(hermite_rate_weights(s), axis=1)                 # (P, 4) in h dx/dt
        self.Lq = np.stack(quadratic_weights(s), axis=1)                    # (P, 3)
        Mq, Mv, Ma, Mu, Ml = masks["dq"], masks["dv"], masks["da"], masks["du"], masks["dlam"]
        self.M_q = Mq
        self.M_v0 = Mq | Mv | Ma
        self.M_a0 = Mv | Ma
        self.Mu, self.Ml = Mu, Ml
        off = L.node_off[self.trip]                                         # (P, 3)
        q0, v0, a0, u0, l0 = L.sl_q.start, L.sl_v.start, L.sl_a.start, L.sl_u.start, L.sl_lam.start
        # local pattern of one sample: (row, column offset, which node) for each group
        groups = [(self.M_q, q0, 0), (self.M_v0, v0, 0), (self.M_a0, a0, 0),
                  (self.M_q, q0, 2), (self.M_v0, v0, 2), (self.M_a0, a0, 2)]
        groups += [(Mu, u0, j) for j in range(3)] + [(Ml, l0, j) for j in range(3)]
        self._groups = groups
        jr, jc = [], []
        rows0 = np.arange(self.P)[:, None] * nv
        for M, c0, j in groups:
            r, c = np.nonzero(M)
            jr.append((rows0 + r[None, :]).ravel())
            jc.append((off[:, j:j + 1] + c0 + c[None, :]).ravel())
        jr.append((rows0 + np.arange(nv)[None, :]).ravel())                 # d / d dt: every row
        jc.append(np.repeat(self.dt_cols, nv))
        self.jr, self.jc = np.concatenate(jr), np.concatenate(jc)
        self.rows = self.P * nv
        self.cl = np.full(self.rows, -float(band))
        self.cu = np.full(self.rows, float(band))

    def scale(self, weight):
        return np.full(self.rows, 0.1 * weight)

    def states(self, E):
        """q, v, dv/dt, u, lam at every sample: (P, nv) x 3, (P, nu), (P, nc, 3)."""
        t = self.trip
        h = E.x[self.dt_cols][:, None]
        H, dH, Lq = self.H, self.dH, self.Lq
        q0, q1, v0, v1, a0, a1 = E.q[t[:, 0]], E.q[t[:, 2]], E.v[t[:, 0]], E.v[t[:, 2]], E.a[t[:, 0]], E.a[t[:, 2]]
        Q = H[:, 0:1] * q0 + H[:, 1:2] * h * v0 + H[:, 2:3] * q1 + H[:, 3:4] * h * v1
        V = H[:, 0:1] * v0 + H[:, 1:2] * h * a0 + H[:, 2:3] * v1 + H[:, 3:4] * h * a1
        A = (dH[:, 0:1] * v0 + dH[:, 2:3] * v1) / h + dH[:, 1:2] * a0 + dH[:, 3:4] * a1
        U = sum(Lq[:, j:j + 1] * E.u[t[:, j]] for j in range(3))
        lam = sum(Lq[:, j, None, None] * E.lam[t[:, j]] for j in range(3))
        return Q, V, A, U, lam

    def values(self, E):
        return E.bn_res.ravel()

    def jac(self, E):
        t = self.trip
        h = E.x[self.dt_cols][:, None, None]
        H, dH, Lq = self.H[:, None, :], self.dH[:, None, :], self.Lq
        Rq, Rv, Ra = E.bn_dq, E.bn_dv, E.bn_da                              # (P, nv, nv)
        blocks = [Rq * H[..., 0:1],
                  Rq * (H[..., 1:2] * h) + Rv * H[..., 0:1] + Ra * (dH[..., 0:1] / h),
                  Rv * (H[..., 1:2] * h) + Ra * dH[..., 1:2],
                  Rq * H[..., 2:3],
                  Rq * (H[..., 3:4] * h) + Rv * H[..., 2:3] + Ra * (dH[..., 2:3] / h),
                  Rv * (H[..., 3:4] * h) + Ra * dH[..., 3:4]]
        parts = [B[:, M] for B, (M, _, _) in zip(blocks, self._groups[:6])]
        nu_mask = self.Mu
        for j in range(3):
            parts.append(np.broadcast_to(E.du[nu_mask], (self.P, int(nu_mask.sum()))) * Lq[:, j:j + 1])
        DL = E.bn_dlam.reshape(self.P, self.L.nv, -1)
        for j in range(3):
            parts.append(DL[:, self.Ml] * Lq[:, j:j + 1])
        # d / d dt: q(s), v(s) and dv/dt(s) through h
        hh = E.x[self.dt_cols][:, None]
        v0, v1, a0, a1 = E.v[t[:, 0]], E.v[t[:, 2]], E.a[t[:, 0]], E.a[t[:, 2]]
        Hs, dHs = self.H, self.dH
        dq_dh = Hs[:, 1:2] * v0 + Hs[:, 3:4] * v1
        dv_dh = Hs[:, 1:2] * a0 + Hs[:, 3:4] * a1
        da_dh = -(dHs[:, 0:1] * v0 + dHs[:, 2:3] * v1) / hh**2
        ddt = (np.einsum("pij,pj->pi", Rq, dq_dh) + np.einsum("pij,pj->pi", Rv, dv_dh)
               + np.einsum("pij,pj->pi", Ra, da_dh))
        parts.append(ddt)
        return np.concatenate([p.ravel() for p in parts])
