"""The free vector X of Eq. 12: where every variable lives.

Order (node by node, so the Jacobian is banded)::

    for each domain n = 0 .. N-1:
        for each node k of domain n:             (NODE = 59 entries for AMBER 3)
            q (nq) | v (nv) | a (nv) | u (nu)
            | lam (nc x 3: lam_n, lam_x-, lam_x+ per point, Eq. 13)
            | gamma (nc x 2: gamma_t, gamma_n per point, Eqs. 13-15)
            | s (power slacks, Eqs. 9-11: "split": 2 nu entries p+_1, p-_1, p+_2, ...
                 with p+ - p- = u_i v_i; "abs": nu entries s_i >= |u_i v_i|)
            after each midpoint node (k odd), when the cost's power is taken between
            the nodes too (``Settings.power_subintervals`` > 2): the power slacks of
            the interval's between-node quadrature points, point-major
            (E points x nu actuators x the same 1 or 2 slacks)
        dt_n                                       (time step of Eq. 3)
        dF of transition n (2 per impulse point: dF_t, dF_n), if it has an impact
    d                                              (COM travel over the step, Eq. 8)

``lam`` and ``gamma`` are in the terrain's contact frame (tangent t, normal n);
the world force of point c is ``lam_n n + (lam_x+ - lam_x-) t``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Layout:
    nq: int
    nv: int
    nu: int
    nc: int
    nodes: tuple          # nodes per domain
    impulse_points: tuple  # per transition: tuple of contact indices
    power_slacks: int = 1  # slacks per actuator: 1 ("abs") or 2 ("split": p+, p-)
    between_points: int = 0  # power quadrature points per interval besides its three nodes

    def __post_init__(self):
        nq, nv, nu, nc = self.nq, self.nv, self.nu, self.nc
        o = 0
        self.sl_q = slice(o, o + nq); o += nq
        self.sl_v = slice(o, o + nv); o += nv
        self.sl_a = slice(o, o + nv); o += nv
        self.sl_u = slice(o, o + nu); o += nu
        self.sl_lam = slice(o, o + 3 * nc); o += 3 * nc
        self.sl_gam = slice(o, o + 2 * nc); o += 2 * nc
        self.sl_s = slice(o, o + self.power_slacks * nu); o += self.power_slacks * nu
        self.node_size = o
        self.interval_size = self.between_points * self.power_slacks * nu
        node_off, dom, loc, dt_idx, imp_idx = [], [], [], [], []
        int_off, int_nodes, int_dom = [], [], []
        o = 0
        for n, M in enumerate(self.nodes):
            for k in range(M):
                node_off.append(o); dom.append(n); loc.append(k)
                o += self.node_size
                if k % 2 == 1:
                    g = len(node_off) - 1
                    int_off.append(o); int_nodes.append((g - 1, g, g + 1)); int_dom.append(n)
                    o += self.interval_size
            dt_idx.append(o); o += 1
            imp = {}
            for c in self.impulse_points[n]:
                imp[c] = (o, o + 1); o += 2
            imp_idx.append(imp)
        self.d_idx = o; o += 1
        self.n = o
        self.node_off = np.array(node_off)
        self.node_domain = np.array(dom)
        self.node_local = np.array(loc)
        self.dt_idx = np.array(dt_idx)
        self.int_off = np.array(int_off, dtype=int)            # (I,) start of each interval's block
        self.int_nodes = np.array(int_nodes, dtype=int).reshape(-1, 3)  # (I, 3) its nodes k-1, k, k+1
        self.int_domain = np.array(int_dom, dtype=int)          # (I,)
        self.imp_idx = imp_idx
        self.N = len(node_off)
        starts = np.cumsum((0,) + tuple(self.nodes))
        self.domain_nodes = [np.arange(starts[i], starts[i + 1]) for i in range(len(self.nodes))]

    # index helpers (global variable indices, arrays over nodes)
    def idx(self, sl: slice, nodes=None) -> np.ndarray:
        """Global indices of a node field: shape (len(nodes), width)."""
        nodes = np.arange(self.N) if nodes is None else np.asarray(nodes)
        return self.node_off[nodes][:, None] + np.arange(sl.start, sl.stop)[None, :]

    def interval_idx(self) -> np.ndarray:
        """Global indices of the between-node power slacks: (I, E, nu, slacks)."""
        E, nu, ps = self.between_points, self.nu, self.power_slacks
        return self.int_off[:, None, None, None] + np.arange(E * nu * ps).reshape(E, nu, ps)[None]

    def node_view(self, x: np.ndarray) -> np.ndarray:
        """(N, node_size) view of the node part of x (nodes are not contiguous
        across domains, so this gathers)."""
        return x[self.node_off[:, None] + np.arange(self.node_size)[None, :]]

    def unpack(self, x: np.ndarray) -> list:
        """Named per-domain views of x: a list (one dict per domain) with
        q, v, a, u (M, .), lam (M, nc, 3), gamma (M, nc, 2), s (M, nu), dt,
        impulses {contact index: (dF_t, dF_n)}; plus ``d`` in each dict."""
        x = np.asarray(x, float)
        if x.shape != (self.n,):
            raise ValueError(f"x: expected shape ({self.n},), got {x.shape}")
        X = self.node_view(x)
        out = []
        for n, nodes in enumerate(self.domain_nodes):
            B = X[nodes]
            out.append(dict(
                q=B[:, self.sl_q], v=B[:, self.sl_v], a=B[:, self.sl_a], u=B[:, self.sl_u],
                lam=B[:, self.sl_lam].reshape(-1, self.nc, 3),
                gamma=B[:, self.sl_gam].reshape(-1, self.nc, 2),
                s=B[:, self.sl_s], dt=float(x[self.dt_idx[n]]),
                impulses={c: x[list(ij)].copy() for c, ij in self.imp_idx[n].items()},
                d=float(x[self.d_idx]),
            ))
        return out
