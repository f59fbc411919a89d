"""Contact algebra of every node at once: the batched evaluation path.

Pinocchio computes, once per configuration, what only it can: the RNEA
derivatives (``tau``, ``dtau/dq``, ``dtau/dv``, ``M``) and the world joint
Jacobian ``data.J``. Everything a contact point needs follows from ``data.J``
by the geometry of a planar chain, for all nodes together as numpy arrays:

* joint origins. Column k of ``data.J`` (WORLD convention) is the spatial axis
  of dof k at the world origin. For a revolute dof about ``s_k e_y`` through
  ``o_k``, its linear part is ``o_k x (s_k e_y) = s_k (-o_kz, 0, o_kx)``;
  ``s_k = +-1`` is its angular y part;
* the contact point ``p_c = o_foot + R_y(theta_c) r_c`` with
  ``theta_c = sum_k s_k q_k + theta0_c`` over the revolute dofs of its chain
  (rotations about one axis add; ``theta0_c`` and ``r_c`` are read from
  Pinocchio at q = 0 and the whole map is checked against Pinocchio's frame
  placements at construction);
* the point Jacobian, column k: ``s_k S (p - o_k)`` for a revolute dof, with
  ``S (x, z) = (z, -x)`` (that is ``e_y x``), the joint's own linear axis for a
  prismatic one;
* second derivatives ``H_km = d J[:, k] / d q_m = -s_k s_m (p - o_max(k,m))``
  (``o_max`` the deeper joint's origin; prismatic dofs contribute nothing), and
  third ``d H_km / d q_n = -s_k s_m s_n S (p - o_max(k,m,n))``. From them:
  ``vel = J v``, ``dvel/dq = sum_k H_k. v_k``, ``acc = J a + sum H_km v_k v_m``,
  ``dacc/dq``, ``dacc/dv = 2 dvel/dq``, and the Hessian of ``f . p(q)`` that the
  ``J^T f`` term of the dynamics needs.

The per-node reference path, :class:`amber_opt.terms.NodeTerms` (Pinocchio's
frame and point-velocity derivatives, node by node), computes the same
quantities; the tests hold the two together to rounding error.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from .model import RobotModel

_XZ = np.array([0, 2])


def _S(r):
    """e_y x r in the x-z plane: (x, z) -> (z, -x); r (..., 2)."""
    return np.stack([r[..., 1], -r[..., 0]], axis=-1)


class BatchTerms:
    """Batched model terms of one robot (all configurations of a call at once).

    Parameters
    ----------
    robot : RobotModel
        A planar chain (every joint revolute about +-y after the PX, PZ base).

    Notes
    -----
    Shapes below: B configurations, nc contact points, nv = nq dofs.
    """

    def __init__(self, robot: RobotModel):
        self.robot = robot
        m = robot.model
        self.model = m
        self.data = m.createData()
        self.nv, self.nc = m.nv, robot.nc
        nv = m.nv
        kinds = {}
        for j in range(1, m.njoints):
            kinds[m.joints[j].idx_v] = m.joints[j].shortname()
        self.revolute = np.array([kinds[k] == "JointModelRY" for k in range(nv)])
        chains, foot_joint = [], []
        for fid in robot.contact_frame_ids:
            jid = m.frames[fid].parentJoint
            foot_joint.append(jid)
            joints = []
            while jid > 0:
                joints.append(jid); jid = m.parents[jid]
            chains.append([m.joints[j].idx_v for j in joints[::-1]])
        # revolute dofs of each chain, root first, padded with sign 0 to a common length
        rev = [[k for k in ch if self.revolute[k]] for ch in chains]
        K = max(len(r) for r in rev)
        self.K = K
        self.rev_idx = np.zeros((self.nc, K), int)
        self._pad = np.zeros((self.nc, K), bool)
        for c, r in enumerate(rev):
            self.rev_idx[c, :len(r)] = r
            self.rev_idx[c, len(r):] = r[-1]
            self._pad[c, len(r):] = True
        # signs of the revolute axes (constant on a planar chain) and the prismatic axes
        q0 = np.zeros(m.nq)
        J0 = pin.computeJointJacobians(m, self.data, q0).copy()
        pin.updateFramePlacements(m, self.data)
        self.sign_all = np.where(self.revolute, np.round(J0[4]), 0.0)
        if np.any(np.abs(self.sign_all[self.revolute]) != 1.0):
            raise ValueError("robot: every revolute joint must turn about +-y for the batched path")
        self.s = np.where(self._pad, 0.0, self.sign_all[self.rev_idx])          # (nc, K)
        # the prismatic (base) columns of every point Jacobian are constant: a template
        self._J0 = np.zeros((self.nc, 2, nv))
        for c, ch in enumerate(chains):
            pri = [k for k in ch if not self.revolute[k]]
            self._J0[c][:, pri] = J0[_XZ][:, pri]
        # foot angle offsets and contact offsets in the foot frame, from q = 0
        self.theta0 = np.zeros(self.nc)
        self.r = np.zeros((self.nc, 2))
        for c, fid in enumerate(robot.contact_frame_ids):
            R = self.data.oMi[foot_joint[c]].rotation
            self.theta0[c] = np.arctan2(R[0, 2], R[0, 0])
            self.r[c] = m.frames[fid].placement.translation[_XZ]
        self.foot_dof = self.rev_idx[np.arange(self.nc), [len(r) - 1 for r in rev]]
        # index tables for o_max(k, m) and o_max(k, m, n) along a chain
        ar = np.arange(K)
        self._max2 = np.maximum.outer(ar, ar)                                   # (K, K)
        self._max3 = np.maximum(self._max2[:, :, None], ar[None, None, :])      # (K, K, K)
        s = self.s
        self._s2 = s[:, :, None] * s[:, None, :]                                # (nc, K, K)
        self._s3 = self._s2[:, :, :, None] * s[:, None, None, :]                # (nc, K, K, K)
        self._valid = ~self._pad                                                # chain entries, not padding
        self._check(np.random.default_rng(7))

    # ------------------------------------------------------------ Pinocchio
    def joint_origins(self, Jw: np.ndarray) -> np.ndarray:
        """World (x, z) of every dof's joint origin from data.J: (B, 6, nv) -> (B, nv, 2)
        (zeros for prismatic dofs)."""
        s = np.where(self.revolute, self.sign_all, 1.0)
        ox = Jw[:, 2, :] / s
        oz = -Jw[:, 0, :] / s
        O = np.stack([ox, oz], axis=-1)
        O[:, ~self.revolute] = 0.0
        return O

    def pinocchio_kinematics(self, Q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``data.J`` of every configuration: (B, nq) -> (B, 6, nv)."""
        m, d = self.model, self.data
        out = np.empty((len(Q), 6, self.nv)) if out is None else out
        for i in range(len(Q)):
            out[i] = pin.computeJointJacobians(m, d, Q[i])
        return out

    # -------------------------------------------------------------- algebra
    def points(self, Q, Jw):
        """Contact positions, Jacobians and chain offsets of B configurations.

        Returns
        -------
        pos (B, nc, 2), J (B, nc, 2, nv), P (B, nc, K, 2) where
        ``P[:, c, k] = p_c - o_(chain k)``.
        """
        O = self.joint_origins(Jw)                                  # (B, nv, 2)
        th = (Q[:, self.rev_idx] * self.s[None]).sum(axis=2) + self.theta0     # (B, nc), nq = nv
        c_, s_ = np.cos(th), np.sin(th)
        rx, rz = self.r[:, 0], self.r[:, 1]
        foot = O[:, self.foot_dof]                                  # (B, nc, 2)
        pos = np.empty((len(Q), self.nc, 2))
        pos[..., 0] = foot[..., 0] + c_ * rx + s_ * rz
        pos[..., 1] = foot[..., 1] - s_ * rx + c_ * rz
        P = pos[:, :, None, :] - O[:, self.rev_idx]                 # (B, nc, K, 2)
        J = np.repeat(self._J0[None], len(Q), axis=0)               # prismatic columns set
        cols = self.s[None, :, :, None] * _S(P)                     # (B, nc, K, 2)
        for c in range(self.nc):
            v = self._valid[c]
            J[:, c][:, :, self.rev_idx[c, v]] = cols[:, c, v].transpose(0, 2, 1)
        return pos, J, P

    def hessians(self, P):
        """``H_km`` (B, nc, K, K, 2) of every chain."""
        return -self._s2[None, ..., None] * P[:, :, self._max2]

    def _to_full(self, A_rev):
        """Chain columns (B, nc, 2, K) -> full (B, nc, 2, nv)."""
        out = np.zeros(A_rev.shape[:3] + (self.nv,))
        for c in range(self.nc):
            v = self._valid[c]
            out[:, c][:, :, self.rev_idx[c, v]] = A_rev[:, c][:, :, v]
        return out

    def velocities(self, J, H, V, with_derivative=True):
        """vel (B, nc, 2) and dvel/dq (B, nc, 2, nv)."""
        vel = np.einsum("bcin,bn->bci", J, V)
        if not with_derivative:
            return vel, None
        Vr = V[:, self.rev_idx]                                      # (B, nc, K)
        d_rev = np.einsum("bckmi,bck->bcim", H, Vr)                 # (B, nc, 2, K)
        return vel, self._to_full(d_rev)

    def accelerations(self, J, H, P, V, A, with_derivative=True):
        """acc (B, nc, 2) = J a + dJ v; dacc/dq, dacc/dv (B, nc, 2, nv)."""
        Vr, Ar = V[:, self.rev_idx], A[:, self.rev_idx]
        VV = Vr[..., :, None] * Vr[..., None, :]                     # (B, nc, K, K)
        acc = np.einsum("bcin,bn->bci", J, A) + np.einsum("bckmi,bckm->bci", H, VV)
        if not with_derivative:
            return acc, None, None
        T = -self._s3[None, ..., None] * _S(P[:, :, self._max3])     # (B, nc, K, K, K, 2)
        dq = np.einsum("bckni,bck->bcin", H, Ar) + np.einsum("bckmni,bckm->bcin", T, VV)
        dv = 2.0 * np.einsum("bckmi,bck->bcim", H, Vr)
        return acc, self._to_full(dq), self._to_full(dv)

    def jtf_dq(self, H, F):
        """d(sum_c J_c^T f_c)/dq for world forces F (B, nc, 2): (B, nv, nv)."""
        out = np.zeros((len(F), self.nv, self.nv))
        W = np.einsum("bckmi,bci->bckm", H, F)                       # (B, nc, K, K)
        for c in range(self.nc):
            v = self._valid[c]
            idx = self.rev_idx[c, v]
            out[:, idx[:, None], idx[None, :]] += W[:, c][:, v][:, :, v]
        return out

    # ------------------------------------------------------------- checking
    def _check(self, rng, probes=3):
        """The batched map against Pinocchio's frame placements and Jacobians."""
        m, d = self.model, self.data
        LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        Q = rng.uniform(-1, 1, (probes, m.nq))
        pos, J, _ = self.points(Q, self.pinocchio_kinematics(Q))
        for i in range(probes):
            pin.computeJointJacobians(m, d, Q[i]); pin.updateFramePlacements(m, d)
            for c, fid in enumerate(self.robot.contact_frame_ids):
                e1 = np.abs(d.oMf[fid].translation[_XZ] - pos[i, c]).max()
                e2 = np.abs(pin.getFrameJacobian(m, d, fid, LWA)[_XZ] - J[i, c]).max()
                if max(e1, e2) > 1e-9:
                    raise ValueError(f"robot: the batched contact kinematics disagree with Pinocchio "
                                     f"(point {c}: position {e1:.1e}, Jacobian {e2:.1e}); is the chain planar?")
