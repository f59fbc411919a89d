"""Eqs. 7-8: domain boundaries, impacts and the periodic map; the anchor."""
from __future__ import annotations

import numpy as np

from .base import Block


class Transition(Block):
    """Boundary between domain n and the next (Eq. 7), or the periodic map (Eq. 8).

    Rows: configuration ``R q_first - q_last`` (the periodic map leaves out x
    and shifts z by the terrain's rise over the step; R is the identity except
    on the periodic map), then velocities: with an impact
    ``M(q_last) (R v_first - v_last) - sum_e J_e^T dF_e``, without one
    ``R v_first - v_last``. The periodic map adds the COM travel
    ``d - (x_com(q_last) - x_com(q_first)) = 0`` (with ``d >= d_min`` a
    variable bound) and, if the terrain fixes the step run,
    ``x_last - x_first - run = 0``.

    ``open_end``: a step between two gaits (``Settings.boundary``), whose first and last states
    are held by their variables' bounds: the periodic map keeps only the COM travel row (the
    cost's d); its configuration, velocity and run rows are left out.
    """

    equation = "Eq. 7"

    def __init__(self, L, n, nxt, relabel_perm, impulse_points, masks, terrain, t, nvec, periodic,
                 open_end=False):
        self.L, self.n, self.periodic, self.open_end = L, n, periodic, open_end
        self.name = "periodic" if periodic else f"boundary_{n + 1}_{nxt + 1}"
        self.equation = "Eq. 8" if periodic else "Eq. 7"
        self.terrain, self.t, self.nvec = terrain, t, nvec
        nq, nv = L.nq, L.nv
        self.g_last = L.domain_nodes[n][-1]
        self.g_first = L.domain_nodes[nxt][0]
        self.perm = np.asarray(relabel_perm)
        self.imp = list(impulse_points)
        self.impact = len(self.imp) > 0
        if open_end and (not periodic or self.impact):
            raise ValueError("boundary: a step between two gaits needs a relabelling transition without a strike "
                             "(the sequence's last)")
        oL, oF = L.node_off[self.g_last], L.node_off[self.g_first]
        q0, v0 = L.sl_q.start, L.sl_v.start
        rr, cc = [], []
        r = 0
        self.q_rows = [] if open_end else [i for i in range(nq) if not (periodic and i == 0)]
        for i in self.q_rows:
            ent = [oF + q0 + self.perm[i], oL + q0 + i]
            if periodic and i == 1:  # z row: + slope * (x_last - x_first)
                ent += [oL + q0 + 0, oF + q0 + 0]
            rr += [r] * len(ent); cc += ent; r += 1
        self.v_row0 = r
        if self.impact:
            Mq = masks["imp_dq"]
            for i in range(nv):
                ent = list(oL + q0 + np.nonzero(Mq[i])[0])            # d/dq_last
                ent += list(oF + v0 + np.arange(nv))                  # d/dv_first (M R)
                ent += list(oL + v0 + np.arange(nv))                  # d/dv_last (-M)
                for c in self.imp:
                    ent += list(L.imp_idx[n][c])                      # d/ddF
                rr += [r] * len(ent); cc += ent; r += 1
        elif not open_end:
            for i in range(nv):
                rr += [r, r]; cc += [oF + v0 + self.perm[i], oL + v0 + i]; r += 1
        self.extra = []
        if periodic:
            if terrain.step_run is not None and not open_end:
                rr += [r, r]; cc += [oL + q0, oF + q0]; self.extra.append("run"); r += 1
            Mc = masks["com"]
            cols = np.nonzero(Mc)[0]
            ent = [L.d_idx] + list(oL + q0 + cols) + list(oF + q0 + cols)
            rr += [r] * len(ent); cc += ent; self.extra.append("com"); r += 1
            self.com_cols = cols
        self.rows = r
        self.jr, self.jc = np.array(rr), np.array(cc)
        self.cl = np.zeros(r)
        self.cu = np.zeros(r)
        if periodic and not open_end:
            self.cl[: len(self.q_rows)][self.q_rows.index(1)] = -terrain.step_height
            self.cu[: len(self.q_rows)][self.q_rows.index(1)] = -terrain.step_height
            if "run" in self.extra:
                k = self.v_row0 + nv
                self.cl[k] = self.cu[k] = terrain.step_run
        self.Mq_imp = masks.get("imp_dq")

    def scale(self, weight):
        """Impact rows (momentum, N s) at 0.01 m g; the rest 1."""
        sc = np.ones(self.rows)
        if self.impact:
            sc[self.v_row0:self.v_row0 + self.L.nv] = 0.1 * weight * 0.1
        return sc

    def velocity_jump(self, E):
        """``R v_first - v_last`` across this transition (nv,)."""
        vF = E.X[self.g_first, self.L.sl_v]
        vL = E.X[self.g_last, self.L.sl_v]
        return vF[self.perm] - vL

    def values(self, E):
        L = self.L
        qF = E.X[self.g_first, L.sl_q]
        qL = E.X[self.g_last, L.sl_q]
        out = []
        for i in self.q_rows:
            val = qF[self.perm[i]] - qL[i]
            if self.periodic and i == 1:
                val += self.terrain.step_slope * (qL[0] - qF[0])
            out.append(val)
        if self.impact:
            out.extend(E.impact[self.n].res)
        elif not self.open_end:
            out.extend(self.velocity_jump(E))
        if self.periodic:
            if "run" in self.extra:
                out.append(qL[0] - qF[0])
            out.append(E.x[L.d_idx] - (E.comx_last - E.comx_first))
        return np.array(out)

    def jac(self, E):
        nv = self.L.nv
        out = []
        for i in self.q_rows:
            out += [1.0, -1.0]
            if self.periodic and i == 1:
                s = self.terrain.step_slope
                out += [s, -s]
        if self.impact:
            I = E.impact[self.n]
            M, dq, dF = I.M, I.dq, I.dF
            MR = np.zeros((nv, nv))
            MR[:, self.perm] = M  # d/dv_first[j] of M (v_first[perm]) : column perm[i] gets M[:, i]
            for i in range(nv):
                out += list(dq[i, self.Mq_imp[i]])
                out += list(MR[i])
                out += list(-M[i])
                for c in self.imp:
                    D = dF[c]  # (nv, 2) world
                    out += [D[i] @ self.t, D[i] @ self.nvec]
        elif not self.open_end:
            out += [1.0, -1.0] * nv
        if self.periodic:
            if "run" in self.extra:
                out += [1.0, -1.0]
            out += [1.0] + list(-E.gcom_last[self.com_cols]) + list(E.gcom_first[self.com_cols])
        return np.array(out)


class Anchor(Block):
    """x of the anchor contact point at the first node equals 0 (where x = 0 is;
    removes the translation invariance of the NLP)."""

    name, equation = "anchor", "origin (Sec. IV-B)"

    def __init__(self, L, c, masks):
        self.L, self.c = L, c
        self.cols = np.nonzero(masks["J"][c])[0]
        self.jr = np.zeros(len(self.cols), int)
        self.jc = L.node_off[0] + L.sl_q.start + self.cols
        self.rows = 1
        self.cl = np.zeros(1)
        self.cu = np.zeros(1)

    def values(self, E):
        return np.array([E.pos[0, self.c, 0]])

    def jac(self, E):
        return E.J[0, self.c, 0, self.cols].copy()
