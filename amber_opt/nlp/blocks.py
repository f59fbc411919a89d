"""Constraint blocks, one per equation of the paper.

Every block declares, once at construction, its number of rows, its local
sparsity pattern (``jr`` local rows, ``jc`` global columns, unique pairs) and
its bounds ``cl, cu``; at each call it returns its values and the Jacobian
values in the order of its pattern, from the evaluation context ``E`` (x and
the per-node model terms, computed once per x by the problem). The problem
stacks blocks, shifting rows once. Modes of contact points (active, inactive,
guard: Eqs. 13-15) never change a block's rows, only the bounds set by the
problem.
"""
from __future__ import annotations

import numpy as np

INF = np.inf


class Block:
    name = "block"
    equation = ""
    rows = 0

    def pattern(self):
        return self.jr, self.jc

    def values(self, E) -> np.ndarray:
        raise NotImplementedError

    def jac(self, E) -> np.ndarray:
        raise NotImplementedError


def _grid(nodes_off, rows_per_node, r_loc, c_loc):
    """Repeat a per-node pattern over nodes: rows g*rows_per_node + r, cols off_g + c."""
    G = len(nodes_off)
    jr = (np.arange(G)[:, None] * rows_per_node + r_loc[None, :]).ravel()
    jc = (np.asarray(nodes_off)[:, None] + c_loc[None, :]).ravel()
    return jr, jc


# --------------------------------------------------------------------- Eq. 3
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


# --------------------------------------------------------------------- Eq. 4
class Dynamics(Block):
    """Constrained dynamics (Eq. 4, first line) at every node::

        rnea(q, v, a) - B u - sum_c J_c(q)^T f_c(lam_c) = 0,
        f_c = lam_n,c n + (lam_x+,c - lam_x-,c) t   (world frame)

    The acceleration-level contact row of Eq. 4 is not imposed (the contact
    is held by the position and velocity rows of Eq. 13; see contact.py).
    """

    name, equation = "dynamics", "Eq. 4"

    def __init__(self, L, masks, t, n):
        self.L = L
        nv, nc = L.nv, L.nc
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

    def values(self, E):
        return E.res.ravel()

    def jac(self, E):
        m = self.masks
        DL = E.dlam.reshape(self.L.N, self.L.nv, -1)
        parts = [E.dq[:, m["dq"]], E.dv[:, m["dv"]], E.da[:, m["da"]],
                 np.broadcast_to(E.du[m["du"]], (self.L.N, int(m["du"].sum()))), DL[:, m["dlam"]]]
        return np.concatenate(parts, axis=1).ravel()


# ----------------------------------------------------------- Eqs. 13-15 (a)
class FrictionCone(Block):
    """Friction cone with the slack split of Eq. 13: ``mu lam_n - lam_x- - lam_x+``
    per point per node. Bounds: >= 0 where active; free where inactive or at a
    guard (there the forces are 0 by their variable bounds, so Eqs. 14-15's
    ``= 0`` holds identically and an equality row would be an empty row)."""

    name, equation = "friction_cone", "Eqs. 13-15"

    def __init__(self, L, mu):
        self.L, self.mu = L, mu
        nc = L.nc
        self.rows = L.N * nc
        r_loc = np.repeat(np.arange(nc), 3)
        c_loc = L.sl_lam.start + np.arange(3 * nc)
        self.jr, self.jc = _grid(L.node_off, nc, r_loc, c_loc)
        self._vals = np.tile(np.tile([mu, -1.0, -1.0], nc), L.N)
        self.cl = np.zeros(self.rows)
        self.cu = np.full(self.rows, INF)

    def values(self, E):
        lam = E.lam  # (N, nc, 3)
        return (self.mu * lam[..., 0] - lam[..., 1] - lam[..., 2]).ravel()

    def jac(self, E):
        return self._vals


# ----------------------------------------------------------- Eqs. 13-16 (b)
class ContactDistance(Block):
    """Terrain distance of every contact point (Eqs. 13-16): ``Phi(p_c(q))``.

    ``= 0`` active and guard, ``>= 0`` inactive; the transcription may leave a
    row free where other rows imply it (see the problem's bounds)."""

    name, equation = "contact_distance", "Eq. 16 (in 13-15)"

    def __init__(self, L, masks, terrain):
        self.L, self.terrain = L, terrain
        nc = L.nc
        self.Mj = masks["J"]  # (nc, nv) bool
        rr, cc = [], []
        for c in range(nc):
            cols = np.nonzero(self.Mj[c])[0]
            rr.append(np.full(len(cols), c)); cc.append(cols + L.sl_q.start)
        self.jr, self.jc = _grid(L.node_off, nc, np.concatenate(rr), np.concatenate(cc))
        self.rows = L.N * nc
        self.cl = np.zeros(self.rows)
        self.cu = np.zeros(self.rows)

    def values(self, E):
        return self.terrain.distance(E.pos[..., 0], E.pos[..., 1]).ravel()

    def jac(self, E):
        gx, gz = self.terrain.distance_grad(E.pos[..., 0], E.pos[..., 1])  # (N, nc)
        G = gx[..., None] * E.J[:, :, 0, :] + gz[..., None] * E.J[:, :, 1, :]  # (N, nc, nv)
        return G[:, self.Mj].ravel()


# ----------------------------------------------------------- Eqs. 13-15 (c)
class ContactVelocity(Block):
    """Contact velocity slacks (Eqs. 13-15): ``gamma - [t; n]^T J_c(q) v`` per
    point per node, 2 rows (tangential, normal). Always ``= 0``; the mode is in
    gamma's bounds (0 active, free inactive, ``gamma_n <= 0`` at a guard)."""

    name, equation = "contact_velocity", "Eqs. 13-15"

    def __init__(self, L, masks, t, n):
        self.L = L
        nc, nv = L.nc, L.nv
        self.R = np.stack([t, n])  # (2, 2): rows t, n
        self.Mvq = masks["dvel_dq"]  # (nc, nv)
        self.Mj = masks["J"]
        rr, cc = [], []
        for c in range(nc):
            for r in range(2):
                row = 2 * c + r
                qc = np.nonzero(self.Mvq[c])[0]
                vc = np.nonzero(self.Mj[c])[0]
                rr += [np.full(len(qc), row), np.full(len(vc), row), [row]]
                cc += [qc + L.sl_q.start, vc + L.sl_v.start, [L.sl_gam.start + row]]
        self.jr, self.jc = _grid(L.node_off, 2 * nc, np.concatenate(rr), np.concatenate(cc))
        self.rows = L.N * nc * 2
        self.cl = np.zeros(self.rows)
        self.cu = np.zeros(self.rows)
        # gather maps for values in pattern order
        self._order = []
        for c in range(nc):
            for r in range(2):
                self._order.append((c, r))

    def values(self, E):
        vel = np.einsum("rk,nck->ncr", self.R, E.vel)  # (N, nc, 2)
        return (E.gam - vel).ravel()

    def jac(self, E):
        DQ = np.einsum("rk,nckv->ncrv", self.R, E.dvel)  # (N, nc, 2, nv)
        DV = np.einsum("rk,nckv->ncrv", self.R, E.J)
        parts = []
        N = self.L.N
        for c, r in self._order:
            parts += [-DQ[:, c, r][:, self.Mvq[c]], -DV[:, c, r][:, self.Mj[c]], np.ones((N, 1))]
        return np.concatenate(parts, axis=1).ravel()


# --------------------------------------------------------------- Eqs. 9-11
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


# ------------------------------------------------------------ Eqs. 7 and 8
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
    """

    equation = "Eq. 7"

    def __init__(self, L, n, nxt, relabel_perm, impulse_points, masks, terrain, t, nvec, periodic):
        self.L, self.n, self.periodic = L, n, periodic
        self.name = "periodic" if periodic else f"boundary_{n + 1}_{nxt + 1}"
        self.equation = "Eq. 8" if periodic else "Eq. 7"
        self.terrain, self.t, self.nvec = terrain, t, nvec
        nq, nv = L.nq, L.nv
        self.g_last = L.domain_nodes[n][-1]
        self.g_first = L.domain_nodes[nxt][0]
        self.perm = np.asarray(relabel_perm)
        self.imp = list(impulse_points)
        self.impact = len(self.imp) > 0
        oL, oF = L.node_off[self.g_last], L.node_off[self.g_first]
        q0, v0 = L.sl_q.start, L.sl_v.start
        rr, cc = [], []
        r = 0
        self.q_rows = [i for i in range(nq) if not (periodic and i == 0)]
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
        else:
            for i in range(nv):
                rr += [r, r]; cc += [oF + v0 + self.perm[i], oL + v0 + i]; r += 1
        self.extra = []
        if periodic:
            if terrain.step_run is not None:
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
        if periodic:
            self.cl[: len(self.q_rows)][self.q_rows.index(1)] = -terrain.step_height
            self.cu[: len(self.q_rows)][self.q_rows.index(1)] = -terrain.step_height
            if "run" in self.extra:
                k = self.v_row0 + nv
                self.cl[k] = self.cu[k] = terrain.step_run
        self.Mq_imp = masks.get("imp_dq")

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
        else:
            out.extend(self.velocity_jump(E))
        if self.periodic:
            if "run" in self.extra:
                out.append(qL[0] - qF[0])
            out.append(E.x[L.d_idx] - (E.comx_last - E.comx_first))
        return np.array(out)

    def jac(self, E):
        L, nv = self.L, self.L.nv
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
        else:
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


# ------------------------------------------------------------- Eq. 4 (b)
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


# --------------------------------------------------- Eq. 16 between nodes
def _hermite_weights(s):
    """Cubic Hermite basis at fraction s: weights of q0, h v0, q1, h v1."""
    return (2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2)


class MidpointDistance(Block):
    """Terrain distance (Eq. 16) of every contact point between adjacent nodes,
    at fractions ``s`` of the cubic Hermite of q with v that the collocation
    implies (``h = dt_n / 2`` the node spacing)::

        q(s) = H00(s) q_0 + H10(s) h v_0 + H01(s) q_1 + H11(s) h v_1

    ``>= 0`` where the point is in contact at neither node (no penetration
    between nodes: a swing toe skimming the ground dipped 0.375 mm below it
    between nodes with node rows only, 0.135 mm with s = 1/2 only);
    ``>= -band_position`` where it is active at a node (index1), free there
    for the exact transcriptions.
    Rows are ordered (pair, fraction, point)."""

    name, equation = "midpoint_distance", "Eq. 16 (between nodes)"

    def __init__(self, L, masks, terrain, fractions=(0.25, 0.5, 0.75)):
        self.L, self.terrain = L, terrain
        self.fr = np.asarray(fractions, float)
        nc = L.nc
        pairs, dts = [], []
        for n, nodes in enumerate(L.domain_nodes):
            for k in range(len(nodes) - 1):
                pairs.append((nodes[k], nodes[k + 1]))
                dts.append(L.dt_idx[n])
        pairs = np.array(pairs)
        S = len(self.fr)
        # one "sample" per (pair, fraction)
        self.pairs = np.repeat(pairs, S, axis=0)
        self.dt_cols = np.repeat(np.array(dts), S)
        self.s = np.tile(self.fr, len(pairs))
        self.W = np.stack(_hermite_weights(self.s), axis=1)  # (P, 4)
        P = len(self.pairs)
        self.Mj = masks["J"]
        off = L.node_off[self.pairs]
        q0, v0 = L.sl_q.start, L.sl_v.start
        jr, jc = [], []
        for c in range(nc):
            cols = np.nonzero(self.Mj[c])[0]
            rows = np.arange(P) * nc + c
            for base, sl0 in ((0, q0), (0, v0), (1, q0), (1, v0)):
                jr.append(np.repeat(rows, len(cols)))
                jc.append((off[:, base:base + 1] + sl0 + cols[None, :]).ravel())
            jr.append(rows); jc.append(self.dt_cols)
        self.jr, self.jc = np.concatenate(jr), np.concatenate(jc)
        self.rows = P * nc
        self.cl = np.zeros(self.rows)
        self.cu = np.full(self.rows, INF)

    def qmid(self, E):
        a, b = self.pairs[:, 0], self.pairs[:, 1]
        h = (E.x[self.dt_cols] / 2)[:, None]
        W = self.W
        return W[:, 0:1] * E.q[a] + W[:, 1:2] * h * E.v[a] + W[:, 2:3] * E.q[b] + W[:, 3:4] * h * E.v[b]

    def values(self, E):
        return self.terrain.distance(E.mid_pos[..., 0], E.mid_pos[..., 1]).ravel()

    def jac(self, E):
        gx, gz = self.terrain.distance_grad(E.mid_pos[..., 0], E.mid_pos[..., 1])  # (P, nc)
        G = gx[..., None] * E.mid_J[:, :, 0, :] + gz[..., None] * E.mid_J[:, :, 1, :]  # (P, nc, nv)
        a, b = self.pairs[:, 0], self.pairs[:, 1]
        h = (E.x[self.dt_cols] / 2)[:, None]
        W = self.W
        dqdt = (W[:, 1:2] * E.v[a] + W[:, 3:4] * E.v[b]) / 2  # d q(s) / d dt
        flat = []
        for c in range(self.L.nc):
            Gc = G[:, c][:, self.Mj[c]]
            flat += [(W[:, 0:1] * Gc).ravel(), (W[:, 1:2] * h * Gc).ravel(),
                     (W[:, 2:3] * Gc).ravel(), (W[:, 3:4] * h * Gc).ravel(),
                     (G[:, c] * dqdt).sum(axis=1)]
        return np.concatenate(flat)


class SoleClearance(Block):
    """Terrain distance (Eq. 16) of points of each sole between its heel and
    toe, on terrains that are not planar (stairs).

    A foot is rigid and its sole straight, so the point a fraction ``b`` from
    heel to toe is ``(1 - b) p_heel + b p_toe`` with Jacobian
    ``(1 - b) J_heel + b J_toe``: no new kinematics. On a planar terrain the
    sole clears the surface when heel and toe do; over a stair edge it need
    not (the riser's corner can sit under the arch). Rows at every node and,
    if ``mid`` (the :class:`MidpointDistance` block) is given, at its samples
    between nodes; ordered (node or sample, foot, fraction).
    ``>= 0`` where neither point of the foot is active at the node (or at
    either node of the pair), else ``>= -band_position`` (index1) or free.
    """

    name, equation = "sole_clearance", "Eq. 16 (sole)"

    def __init__(self, L, masks, terrain, feet, fractions=(0.25, 0.5, 0.75), mid=None):
        self.L, self.terrain, self.mid = L, terrain, mid
        self.feet = [tuple(f) for f in feet]
        self.b = np.asarray(fractions, float)
        Mj = masks["J"]
        self.cols = [np.nonzero(Mj[c1] | Mj[c2])[0] for c1, c2 in self.feet]
        nb = len(self.b)
        q0, v0 = L.sl_q.start, L.sl_v.start
        # node part
        r_loc, c_loc = [], []
        row = 0
        for cols in self.cols:
            for _ in range(nb):
                r_loc.append(np.full(len(cols), row)); c_loc.append(cols + q0); row += 1
        self.per_node = row
        jr, jc = _grid(L.node_off, row, np.concatenate(r_loc), np.concatenate(c_loc))
        self.node_rows = L.N * row
        jr_all, jc_all = [jr], [jc]
        # between nodes
        self.mid_rows = 0
        if mid is not None:
            P = len(mid.pairs)
            off = L.node_off[mid.pairs]
            base = self.node_rows
            per_sample_r, per_sample_c = [], []
            for f, cols in enumerate(self.cols):
                k = len(cols)
                for bi in range(nb):
                    r = f * nb + bi
                    ents = [off[:, 0:1] + q0 + cols, off[:, 0:1] + v0 + cols,
                            off[:, 1:2] + q0 + cols, off[:, 1:2] + v0 + cols, mid.dt_cols[:, None]]
                    per_sample_c.append(np.concatenate(ents, axis=1))          # (P, 4k + 1)
                    per_sample_r.append(np.full((P, 4 * k + 1), r))
            C = np.concatenate(per_sample_c, axis=1)
            R = np.concatenate(per_sample_r, axis=1) + base + np.arange(P)[:, None] * self.per_node
            jr_all.append(R.ravel()); jc_all.append(C.ravel())
            self.mid_rows = P * self.per_node
        self.jr, self.jc = np.concatenate(jr_all), np.concatenate(jc_all)
        self.rows = self.node_rows + self.mid_rows
        self.cl = np.zeros(self.rows)
        self.cu = np.full(self.rows, INF)

    def _blend(self, A):
        """(1 - b) A[:, heel] + b A[:, toe] for every foot and fraction: (K, nf, nb, ...)."""
        c1 = [f[0] for f in self.feet]; c2 = [f[1] for f in self.feet]
        b = self.b.reshape((1, 1, -1) + (1,) * (A.ndim - 2))
        return (1 - b) * A[:, c1, None] + b * A[:, c2, None]

    def values(self, E):
        out = []
        for pos in ([E.pos, E.mid_pos] if self.mid is not None else [E.pos]):
            P = self._blend(pos)
            out.append(self.terrain.distance(P[..., 0], P[..., 1]).ravel())
        return np.concatenate(out)

    def _grad(self, pos, J):
        P, JJ = self._blend(pos), self._blend(J)                   # (K, nf, nb, 2), (K, nf, nb, 2, nv)
        gx, gz = self.terrain.distance_grad(P[..., 0], P[..., 1])  # (K, nf, nb)
        return gx[..., None] * JJ[..., 0, :] + gz[..., None] * JJ[..., 1, :]  # (K, nf, nb, nv)

    def jac(self, E):
        G = self._grad(E.pos, E.J)
        out = [np.concatenate([G[:, f][:, :, cols].reshape(len(G), -1) for f, cols in enumerate(self.cols)],
                              axis=1).ravel()]
        if self.mid is not None:
            mid = self.mid
            G = self._grad(E.mid_pos, E.mid_J)
            a, b_ = mid.pairs[:, 0], mid.pairs[:, 1]
            h = (E.x[mid.dt_cols] / 2)[:, None, None]
            W = mid.W[:, None, :]
            dqdt = (mid.W[:, 1:2] * E.v[a] + mid.W[:, 3:4] * E.v[b_]) / 2  # (P, nv)
            parts = []
            for f, cols in enumerate(self.cols):
                Gc = G[:, f][:, :, cols]                                      # (P, nb, k)
                dt = (G[:, f] * dqdt[:, None, :]).sum(-1)[..., None]         # (P, nb, 1)
                parts.append(np.concatenate([W[..., 0:1] * Gc, W[..., 1:2] * h * Gc, W[..., 2:3] * Gc,
                                             W[..., 3:4] * h * Gc, dt], axis=2).reshape(len(G), -1))
            out.append(np.concatenate(parts, axis=1).ravel())
        return np.concatenate(out)
