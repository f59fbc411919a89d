"""The evaluation data of one x: every model term the blocks read, all nodes at once.

:class:`Evaluator` refills one :class:`EvalData` per x (Pinocchio's outputs
into preallocated arrays, the batched terms as new arrays). Pinocchio runs once per configuration (the RNEA derivatives at the nodes, the
joint Jacobians at the between-node samples); the contact algebra around it is
batched over nodes (:mod:`amber_opt.batch`). The impact maps (one per
transition with a strike) and the two COM terms of Eq. 8 stay per call.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..batch import BatchTerms
from ..terms import NodeTerms


@dataclass
class ImpactData:
    """Impact residual of one transition (Eq. 7/8): ``M(q-) dv - sum_e J_e^T dF_e``.

    ``res (nv,)``, ``dq (nv, nv)``, ``M (nv, nv)`` (= d/d dv), ``dF {c: (nv, 2)}``.
    """

    res: np.ndarray
    dq: np.ndarray
    M: np.ndarray
    dF: dict


@dataclass
class EvalData:
    """Model terms at one x. N nodes, P between-node samples, nc points.

    Views of x: ``x (n,)``, ``X (N, node_size)`` (a gathered copy), ``q, v, a (N, nv)``,
    ``u (N, nu)``, ``lam (N, nc, 3)``, ``gam (N, nc, 2)``, ``s (N, slacks)``,
    ``F (N, nc, 2)`` world contact forces.

    Pinocchio's outputs: ``tau (N, nv)`` (RNEA), ``Jw (N, 6, nv)`` and ``mid_Jw (P, 6, nv)``
    (world joint Jacobians, ``data.J``).

    Values (always): ``res (N, nv)`` dynamics residual of Eq. 4,
    ``pos (N, nc, 2)``, ``J (N, nc, 2, nv)``, ``vel (N, nc, 2)``, ``acc (N, nc, 2)``
    (classical, zero unless the acceleration rows are used), ``mid_q (P, nq)``,
    ``mid_pos (P, nc, 2)``, ``mid_J (P, nc, 2, nv)``, ``impact {transition: ImpactData}``,
    ``bn_res (S, nv)`` the dynamics residual at the S between-node samples of
    :class:`~amber_opt.nlp.blocks.dynamics.BetweenNodeDynamics` (with ``bn_dq, bn_dv, bn_da
    (S, nv, nv)`` and ``bn_dlam (S, nv, nc, 3)`` with respect to its q, v, dv/dt and forces),
    ``comx_first, comx_last`` and gradients ``gcom_first, gcom_last (nv,)``.

    Derivatives (``deriv`` True): ``dq, dv, da (N, nv, nv)`` of ``res``, ``du (nv, nu)``,
    ``dlam (N, nv, nc, 3)`` (d res / d (lam_n, lam_x-, lam_x+)), ``dvel (N, nc, 2, nv)``
    (d vel / dq; d vel / dv is J), ``dacc_q, dacc_v (N, nc, 2, nv)``.
    """

    N: int
    P: int
    nv: int
    nc: int
    deriv: bool = False
    x: np.ndarray | None = None
    X: np.ndarray | None = None
    q: np.ndarray | None = None
    v: np.ndarray | None = None
    a: np.ndarray | None = None
    u: np.ndarray | None = None
    lam: np.ndarray | None = None
    gam: np.ndarray | None = None
    s: np.ndarray | None = None
    F: np.ndarray | None = None
    tau: np.ndarray | None = None
    Jw: np.ndarray | None = None
    mid_Jw: np.ndarray | None = None
    res: np.ndarray | None = None
    pos: np.ndarray | None = None
    J: np.ndarray | None = None
    vel: np.ndarray | None = None
    acc: np.ndarray | None = None
    dq: np.ndarray | None = None
    dv: np.ndarray | None = None
    da: np.ndarray | None = None
    du: np.ndarray | None = None
    dlam: np.ndarray | None = None
    dvel: np.ndarray | None = None
    dacc_q: np.ndarray | None = None
    dacc_v: np.ndarray | None = None
    mid_q: np.ndarray | None = None
    mid_pos: np.ndarray | None = None
    mid_J: np.ndarray | None = None
    bn_res: np.ndarray | None = None
    bn_dq: np.ndarray | None = None
    bn_dv: np.ndarray | None = None
    bn_da: np.ndarray | None = None
    bn_dlam: np.ndarray | None = None
    impact: dict = field(default_factory=dict)
    comx_first: float = 0.0
    comx_last: float = 0.0
    gcom_first: np.ndarray | None = None
    gcom_last: np.ndarray | None = None


def structural_masks(robot, terms, t, nvec, probes=4) -> dict:
    """Structural nonzeros of the per-node derivatives, from seeded random
    states (``terms`` a NodeTerms with accelerations): the blocks' patterns
    are built from these once. Keys: ``dq, dv, da, du (nv, nv|nu)`` of the
    dynamics residual, ``dlam (nv, 3 nc)``, ``J, dvel_dq, dacc_dq, dacc_dv
    (nc, nv)`` (any of x, z), ``imp_dq (nv, nv)`` of the impact residual,
    ``com (nv,)`` of the COM x."""
    r, T = robot, terms
    rng = np.random.default_rng(12345)
    nv, nc = r.nv, r.nc
    shapes = dict(dq=(nv, nv), dv=(nv, nv), da=(nv, nv), dlam=(nv, 3 * nc), J=(nc, nv), dvel_dq=(nc, nv),
                  imp_dq=(nv, nv), com=(nv,), dacc_dq=(nc, nv), dacc_dv=(nc, nv))
    mk = {k: np.zeros(sh, bool) for k, sh in shapes.items()}
    dF = np.stack([nvec, -t, t], axis=1)  # d f_world / d (lam_n, lam_x-, lam_x+)
    for _ in range(probes):
        q = rng.uniform(-1, 1, r.nq); v = rng.normal(size=nv); a = rng.normal(size=nv)
        u = rng.normal(size=r.nu); f = rng.normal(size=(nc, 2)) * 50
        T.calc(q, v, a, u, f)
        mk["dq"] |= T.d_q != 0; mk["dv"] |= T.d_v != 0; mk["da"] |= T.d_a != 0
        for c in range(nc):
            mk["dlam"][:, 3 * c:3 * c + 3] |= (T.d_f[c] @ dF) != 0
            mk["J"][c] |= np.any(T.J[c] != 0, axis=0)
            mk["dvel_dq"][c] |= np.any(T.dvel_dq[c] != 0, axis=0)
            mk["dacc_dq"][c] |= np.any(T.dacc_dq[c] != 0, axis=0)
            mk["dacc_dv"][c] |= np.any(T.dacc_dv[c] != 0, axis=0)
        _, dq, _, _ = T.impact(q, rng.normal(size=nv), {c: rng.normal(size=2) for c in range(nc)})
        mk["imp_dq"] |= dq != 0
        mk["com"] |= T.com_x(q)[1] != 0
    mk["du"] = r.B != 0
    return mk


class Evaluator:
    """Fills :class:`EvalData` for a problem's layout.

    Parameters
    ----------
    layout : Layout
    robot : RobotModel
    t, nvec : (2,) arrays
        Tangent and normal of the contact frame (forces are ``lam_n n + lam_x t``).
    midpoints : MidpointDistance or None
        The block whose samples need kinematics between nodes.
    impacts : dict {transition n: Transition block}
    with_acceleration : bool
        Compute the contact accelerations (the index1 rows).
    """

    def __init__(self, layout, robot, t, nvec, midpoints=None, impacts=None, with_acceleration=True,
                 between=None):
        self.L, self.robot = layout, robot
        self.between = between
        self.t, self.nvec = np.asarray(t, float), np.asarray(nvec, float)
        self.mid = midpoints
        self.impacts = dict(impacts or {})
        self.with_acceleration = with_acceleration
        self.batch = BatchTerms(robot)
        self.terms = NodeTerms(robot)       # impacts and COM (a few calls per x)
        m = robot.model
        self.model, self.data = m, m.createData()
        L = layout
        N, nv, nc = L.N, robot.nv, robot.nc
        P = 0 if midpoints is None else len(midpoints.pairs)
        self._gather = L.node_off[:, None] + np.arange(L.node_size)[None, :]
        E = EvalData(N=N, P=P, nv=nv, nc=nc)
        E.du = -robot.B
        E.tau = np.empty((N, nv))
        E.Jw = np.empty((N, 6, nv))
        E.dq = np.empty((N, nv, nv)); E.dv = np.empty((N, nv, nv)); E.da = np.empty((N, nv, nv))
        E.mid_Jw = np.empty((P, 6, nv))
        E.acc = np.zeros((N, nc, 2))
        self.E = E
        iu = np.arange(nv)
        self._lower = iu[:, None] > iu[None, :]
        self._BT = robot.B.T.copy()                                     # (nu, nv)
        # dres/dlam factors: d f_world / d (lam_n, lam_x-, lam_x+) = (n, -t, t)
        self._dF = np.stack([self.nvec, -self.t, self.t], axis=1)      # (2, 3)

    def _between(self, E, deriv):
        """Eq. 4 at the between-node samples (Pinocchio once per sample, contact algebra batched)."""
        m, d, b = self.model, self.data, self.batch
        Q, V, A, U, lam = self.between.states(E)
        S, nv = len(Q), self.robot.nv
        F = lam[..., 0:1] * self.nvec + (lam[..., 2:3] - lam[..., 1:2]) * self.t
        tau, Jw = np.empty((S, nv)), np.empty((S, 6, nv))
        if deriv:
            dq, dv, da = np.empty((S, nv, nv)), np.empty((S, nv, nv)), np.empty((S, nv, nv))
            for i in range(S):
                pin.computeRNEADerivatives(m, d, Q[i], V[i], A[i])
                tau[i] = d.tau; dq[i] = d.dtau_dq; dv[i] = d.dtau_dv; da[i] = d.M; Jw[i] = d.J
            da[:, self._lower] = da.transpose(0, 2, 1)[:, self._lower]
        else:
            for i in range(S):
                tau[i] = pin.rnea(m, d, Q[i], V[i], A[i])
                Jw[i] = pin.computeJointJacobians(m, d, Q[i])
        _, J, Pc = b.points(Q, Jw)
        E.bn_res = tau - np.einsum("gcin,gci->gn", J, F) - U @ self._BT
        if deriv:
            E.bn_dq = dq - b.jtf_dq(b.hessians(Pc), F)
            E.bn_dv, E.bn_da = dv, da
            E.bn_dlam = -np.einsum("gcin,ij->gncj", J, self._dF)

    def __call__(self, x: np.ndarray, deriv: bool) -> EvalData:
        L, E, b = self.L, self.E, self.batch
        m, d = self.model, self.data
        x = np.array(x, dtype=float)
        E.x = x
        E.X = X = x[self._gather]
        E.q, E.v, E.a, E.u = X[:, L.sl_q], X[:, L.sl_v], X[:, L.sl_a], X[:, L.sl_u]
        E.lam = X[:, L.sl_lam].reshape(L.N, L.nc, 3)
        E.gam = X[:, L.sl_gam].reshape(L.N, L.nc, 2)
        E.s = X[:, L.sl_s]
        E.F = E.lam[..., 0:1] * self.nvec + (E.lam[..., 2:3] - E.lam[..., 1:2]) * self.t
        q, v, a = E.q, E.v, E.a
        # Pinocchio, once per node
        if deriv:
            for g in range(L.N):
                pin.computeRNEADerivatives(m, d, q[g], v[g], a[g])
                E.tau[g] = d.tau; E.dq[g] = d.dtau_dq; E.dv[g] = d.dtau_dv; E.da[g] = d.M; E.Jw[g] = d.J
            E.da[:, self._lower] = E.da.transpose(0, 2, 1)[:, self._lower]   # M: upper -> full
        else:
            for g in range(L.N):
                E.tau[g] = pin.rnea(m, d, q[g], v[g], a[g])
                E.Jw[g] = pin.computeJointJacobians(m, d, q[g])
        # contact algebra, all nodes at once
        E.pos, E.J, Pc = b.points(q, E.Jw)
        H = b.hessians(Pc)
        E.vel, E.dvel = b.velocities(E.J, H, v, with_derivative=deriv)
        if self.with_acceleration:
            E.acc, E.dacc_q, E.dacc_v = b.accelerations(E.J, H, Pc, v, a, with_derivative=deriv)
        E.res = E.tau - np.einsum("gcin,gci->gn", E.J, E.F) - E.u @ self._BT
        if deriv:
            E.dq -= b.jtf_dq(H, E.F)
            # d res / d lam = -J^T (n, -t, t): (N, nv, nc, 3)
            E.dlam = -np.einsum("gcin,ij->gncj", E.J, self._dF)
        E.deriv = deriv
        # between-node samples: kinematics only
        if self.mid is not None:
            E.mid_q = Qm = self.mid.qmid(E)
            for i in range(len(Qm)):
                E.mid_Jw[i] = pin.computeJointJacobians(m, d, Qm[i])
            E.mid_pos, E.mid_J, _ = b.points(Qm, E.mid_Jw)
        if self.between is not None:
            self._between(E, deriv)
        # impacts (Eq. 7/8) and the COM travel of Eq. 8
        T = self.terms
        E.impact = {}
        for n, blk in self.impacts.items():
            imp = L.imp_idx[n]
            F = {c: x[it] * self.t + x[inn] * self.nvec for c, (it, inn) in imp.items()}
            res, dq_, M, dF = T.impact(X[blk.g_last, L.sl_q], blk.velocity_jump(E), F)
            E.impact[n] = ImpactData(res=res, dq=dq_, M=M, dF=dF)
        g0, g1 = L.domain_nodes[0][0], L.domain_nodes[-1][-1]
        E.comx_first, E.gcom_first = T.com_x(X[g0, L.sl_q])
        E.comx_last, E.gcom_last = T.com_x(X[g1, L.sl_q])
        return E
