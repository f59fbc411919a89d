"""Eqs. 13-16: the generalized contact constraints at the nodes.

Every block here has the same rows at every node of every domain; the
contact mode of a point (active, inactive, guard) only changes the bounds
each block reads from the compiled :class:`~amber_opt.nlp.schedule.ContactSchedule`
(the table in :mod:`amber_opt.nlp.schedule`).
"""
from __future__ import annotations

import numpy as np

from ...hybrid import GUARD, INACTIVE

from .base import INF, Block, _grid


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

    def bounds(self, sched, settings):
        return np.where(sched.active, 0.0, -INF).ravel(), np.full(self.rows, INF)

    def scale(self, weight):
        return np.full(self.rows, weight)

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

    def bounds(self, sched, settings):
        """``= 0`` at guards and where an active point's row is imposed,
        ``>= 0`` inactive; an active point's row not imposed is free, or in
        ``+-band_position`` (index1)."""
        lo = np.zeros(sched.modes.shape)
        hi = np.where(sched.modes == INACTIVE, INF, 0.0)
        if settings.swing_clearance > 0:  # a margin: the swinging foot well above the surface mid-swing
            lo[sched.swing_mid] = settings.swing_clearance
        act = sched.active
        if sched.transcription == "index1":
            bp = settings.band_position
            lo[act], hi[act] = -bp, bp
        else:
            free = act & ~sched.imposed[..., 0]
            lo[free], hi[free] = -INF, INF
        return lo.ravel(), hi.ravel()

    def scale(self, weight):
        """Typical size m g: these rows (m, a 0.1 mm band at active nodes) are
        weighted down by about 300 in IPOPT's scaled problem. A tuning value,
        measured on flat seeds 0-19, not derived (benchmarks/README.md, "Row
        scaling")."""
        return np.full(self.rows, float(weight))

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
        nc = L.nc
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

    def bounds(self, sched, settings):
        """``= 0``, except with ``unbounded_velocity="drop"``: no bound where
        Eqs. 14-15 leave gamma unbounded (then gamma is fixed at 0 and the row
        is not passed to IPOPT)."""
        lo = np.zeros(sched.modes.shape + (2,))
        hi = np.zeros(sched.modes.shape + (2,))
        if settings.unbounded_velocity == "drop":
            free = free_velocity_rows(sched)
            lo[free], hi[free] = -INF, INF
        return lo.ravel(), hi.ravel()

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


def free_velocity_rows(sched):
    """(N, nc, 2) bool: velocity rows whose gamma Eqs. 14-15 leave unbounded
    (both components of an inactive point, the tangential one at a guard)."""
    inactive = sched.modes == INACTIVE
    guard = sched.modes == GUARD
    return np.stack([inactive | guard, inactive], axis=-1)


class ContactSlip(Block):
    """No slip in position (Eqs. 13-15, setting ``slip_band``): the tangential
    displacement of every contact point from its position at its domain's first
    node, ``t . (p_c(q_k) - p_c(q_first))``.

    The velocity rows of Eqs. 13-15 hold an active point's tangential velocity
    at the nodes; this holds its tangential position. Rows at every node but a
    domain's first (where the row is zero), for every point; ``+-slip_band``
    where the point is active, free elsewhere (IPOPT does not see free rows).
    ``t`` is the terrain's tangent (its mean slope on stairs), the direction
    ``verify`` measures sliding in."""

    name, equation = "contact_slip", "Eqs. 13-15 (no slip, in position)"

    def __init__(self, L, masks, t):
        self.L, self.t = L, np.asarray(t, float)
        nc = L.nc
        self.Mj = masks["J"]
        first = np.empty(L.N, dtype=np.int64)
        for nodes in L.domain_nodes:
            first[nodes] = nodes[0]
        self.first = first
        self.g = np.nonzero(first != np.arange(L.N))[0]  # nodes whose rows can move
        jr, jc = [], []
        for c in range(nc):
            cols = np.nonzero(self.Mj[c])[0] + L.sl_q.start
            rows = np.repeat(self.g * nc + c, len(cols))
            jr += [rows, rows]
            jc += [(L.node_off[self.g][:, None] + cols[None, :]).ravel(),
                   (L.node_off[first[self.g]][:, None] + cols[None, :]).ravel()]
        self.jr, self.jc = np.concatenate(jr), np.concatenate(jc)
        self.rows = L.N * nc

    def bounds(self, sched, settings):
        """``+-slip_band`` where the point is active (but at its domain's first
        node), free elsewhere (the block exists only when ``slip_band`` is set)."""
        lo = np.full(sched.modes.shape, -INF)
        hi = np.full(sched.modes.shape, INF)
        act = np.zeros_like(sched.active)
        act[self.g] = sched.active[self.g]
        lo[act], hi[act] = -settings.slip_band, settings.slip_band
        return lo.ravel(), hi.ravel()

    def values(self, E):
        s = E.pos @ self.t  # (N, nc)
        return (s - s[self.first]).ravel()

    def jac(self, E):
        G = np.einsum("gcin,i->gcn", E.J, self.t)  # (N, nc, nv): t^T J_c
        out = []
        for c in range(self.L.nc):
            m = self.Mj[c]
            out += [G[self.g, c][:, m].ravel(), -G[self.first[self.g], c][:, m].ravel()]
        return np.concatenate(out)


class BetweenNodeCone(Block):
    """The friction cone of Eq. 13 between the nodes: at the cost's between-node points s of every
    interval (k-1, k, k+1), on the contact forces' quadratic through the three nodes,
    ``mu f_n(s) - f_t(s) >= 0`` and ``mu f_n(s) + f_t(s) >= 0`` per point active in the
    interval's domain (with ``f_n = lam_n``, ``f_t = lam_x+ - lam_x-``; the two rows give
    ``f_n(s) >= 0`` too): at the nodes the forces are in the cone, between them their
    quadratic may leave it. Rows (interval, point s, contact, sign); free where inactive."""

    name, equation = "between_node_cone", "Eq. 13 (between nodes)"

    def __init__(self, L, mu, fractions):
        from ...hermite_simpson import quadratic_weights
        self.L, self.mu = L, float(mu)
        self.f = np.asarray(fractions, float)
        E_, nc, I = len(self.f), L.nc, len(L.int_off)
        self.Lq = np.stack(quadratic_weights(self.f), axis=1)             # (E, 3)
        off = L.node_off[L.int_nodes]                                        # (I, 3)
        l0 = L.sl_lam.start
        # row (i, e, c, sign): columns lam_n, lam_x-, lam_x+ of point c at the 3 nodes
        coef = np.array([[self.mu, 1.0, -1.0], [self.mu, -1.0, 1.0]])       # (sign, component)
        R = np.arange(I * E_ * nc * 2).reshape(I, E_, nc, 2)
        rows, cols, vals = [], [], []
        for j in range(3):
            for comp in range(3):
                col = off[:, j, None] + l0 + 3 * np.arange(nc)[None, :] + comp          # (I, nc)
                rows.append(R)
                cols.append(np.broadcast_to(col[:, None, :, None], R.shape))
                vals.append(np.broadcast_to(self.Lq[None, :, j, None, None] * coef[None, None, None, :, comp],
                                            R.shape))
        self.jr = np.concatenate([r.ravel() for r in rows])
        self.jc = np.concatenate([c.ravel() for c in cols])
        self._vals = np.concatenate([v.ravel() for v in vals])
        self.rows = R.size
        self._shape = R.shape
        self.cl = np.zeros(self.rows)
        self.cu = np.full(self.rows, INF)

    def bounds(self, sched, settings):
        act = sched.active[self.L.int_nodes[:, 1]]                           # (I, nc): the domain's points
        lo = np.where(act[:, None, :, None], 0.0, -INF)
        return np.broadcast_to(lo, self._shape).ravel().copy(), np.full(self.rows, INF)

    def scale(self, weight):
        return np.full(self.rows, weight)

    def values(self, E):
        lam = E.lam[self.L.int_nodes]                                         # (I, 3, nc, 3)
        ls = np.einsum("ej,ijck->ieck", self.Lq, lam)                         # (I, E, nc, 3)
        fn, ft = ls[..., 0], ls[..., 2] - ls[..., 1]
        return np.stack([self.mu * fn - ft, self.mu * fn + ft], axis=-1).ravel()

    def jac(self, E):
        return self._vals
