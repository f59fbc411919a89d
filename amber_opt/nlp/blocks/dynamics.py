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

    def __init__(self, L, masks, t, n):
        self.L = L
        nv = L.nv
        self.t, self.nrm = t, n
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
