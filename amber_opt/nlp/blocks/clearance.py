"""Eq. 16 between nodes and along stair soles."""
from __future__ import annotations

import numpy as np

from ...hermite_simpson import hermite_weights
from .base import INF, Block, _grid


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
        self.W = np.stack(hermite_weights(self.s), axis=1)  # (P, 4)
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

    def bounds(self, sched, settings):
        """``>= clearance_margin`` (default 0) where the point is
        active at neither node of the pair; where
        it is active at one, ``>= -band_position`` (index1) or free. With
        ``band_between_nodes`` (index1), where it is active at both nodes (it
        stays in contact) also ``<= band_position``: the drift band then holds
        between nodes too, not only at them. With ``stance_rows_between_nodes``
        False (and no band), rows of a point active at both nodes get no bound."""
        act = sched.active_at_either(self.pairs)
        A = sched.active
        both = A[self.pairs[:, 0]] & A[self.pairs[:, 1]]
        hi = np.full(act.shape, INF)
        if sched.transcription == "index1":
            bp = settings.band_position
            lo = np.where(act, -bp, settings.clearance_margin)
            if settings.band_between_nodes:
                hi[both] = bp
            elif not settings.stance_rows_between_nodes:
                lo[both] = -INF      # no bound: IPOPT never sees these rows
        else:
            lo = np.where(act, -INF, settings.clearance_margin)
        return lo.ravel(), hi.ravel()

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

    def bounds(self, sched, settings):
        """``>= 0`` where neither point of the foot is active at the node
        (``>= clearance_margin`` at the samples of a pair where it is active at
        neither node), else ``>= -band_position`` (index1) or free."""
        lo_act = -settings.band_position if sched.transcription == "index1" else -INF
        nb = len(self.b)

        def foot_rows(active):  # (K, nc) -> (K * nf * nb,)
            A = np.stack([active[:, list(f)].any(axis=1) for f in self.feet], axis=1)
            return np.repeat(A[..., None], nb, axis=2).ravel()
        node = foot_rows(sched.active)
        lo = [np.where(node, lo_act, 0.0)]
        if self.mid is not None:  # between nodes: a swinging foot keeps the clearance margin
            lo.append(np.where(foot_rows(sched.active_at_either(self.mid.pairs)), lo_act,
                               settings.clearance_margin))
        return np.concatenate(lo), np.full(self.rows, INF)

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
