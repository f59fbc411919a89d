"""Per-node model terms and their analytic derivatives (Pinocchio, no AD, no FD).

One :class:`NodeTerms` object owns Pinocchio ``Data`` workspaces and
preallocated output arrays; :meth:`NodeTerms.calc` fills, from a single
kinematic pass, everything a collocation node needs:

* the dynamics residual of Eq. (4),
  ``r = rnea(q, v, a) - B u - sum_c J_c(q)^T f_c`` with world-frame forces
  ``f_c = (f_x, f_z)``, and ``dr/dq, dr/dv, dr/da (= M), dr/du (= -B),
  dr/df_c (= -J_c^T)``;
* contact point positions ``p_c (x, z)`` with Jacobians ``J_c`` (2 x nv);
* contact point velocities ``J_c v`` with ``d(J_c v)/dq`` (``d/dv = J_c``), from
  Pinocchio's point-velocity derivatives;
* with ``with_acceleration=True``, the classical acceleration of every contact
  point ``J_c a + dJ_c v`` and its derivatives in q and v (``d/da = J_c``).

The force term. Pinocchio's external forces live in joint frames; our forces
are fixed in the world. For a planar chain of revolute joints about +y, the
generalised force of a world-fixed force ``f`` at point ``p`` on joint ``j`` is
``f_x (p_z - o_jz) - f_z (p_x - o_jx)`` (``o_j`` the joint's origin), and its
derivative with respect to rotational coordinate ``k`` on the same chain is
``-f . (p - o_max(j,k))`` where ``o_max(j,k)`` is the deeper of the two
joints' origins; translational coordinates contribute nothing. This is the
Hessian of ``f . p(q)``, computed from Pinocchio's placements.

:meth:`NodeTerms.impact` gives the impact map residual of Eq. (7)/(8),
``M(q) dv - sum_e J_e^T dF_e``, and its derivatives (``M dv`` is
``rnea(q, 0, dv)`` of the zero-gravity model, differentiated by Pinocchio's
RNEA derivatives). :meth:`NodeTerms.com_x` gives the centre-of-mass x and its
gradient.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from .model import RobotModel

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_XZ = np.array([0, 2])


class NodeTerms:
    """Workspace for the per-node terms of one robot.

    Outputs after :meth:`calc` (all owned arrays, overwritten by the next call):

    ``res (nv,)``, ``d_q, d_v, d_a (nv, nv)``, ``d_u (nv, nu)``,
    ``d_f (nc, nv, 2)`` (``d res / d f_c``), ``pos (nc, 2)``, ``J (nc, 2, nv)``,
    ``vel (nc, 2)``, ``dvel_dq (nc, 2, nv)`` (``dvel/dv`` is ``J``), and with
    accelerations ``acc (nc, 2)``, ``dacc_dq, dacc_dv (nc, 2, nv)``.
    """

    def __init__(self, robot: RobotModel, with_acceleration: bool = False):
        self.robot = robot
        self.with_acceleration = with_acceleration
        m = robot.model
        self.data = m.createData()
        self.data_ng = robot.model_no_gravity.createData()
        nv, nc, nu = m.nv, robot.nc, robot.nu
        self.nv, self.nc, self.nu = nv, nc, nu
        self.B = robot.B
        self.res = np.zeros(nv)
        self.d_q = np.zeros((nv, nv))
        self.d_v = np.zeros((nv, nv))
        self.d_a = np.zeros((nv, nv))
        self.d_u = -self.B
        self.d_f = np.zeros((nc, nv, 2))
        self.pos = np.zeros((nc, 2))
        self.J = np.zeros((nc, 2, nv))
        self.vel = np.zeros((nc, 2))
        self.dvel_dq = np.zeros((nc, 2, nv))
        self.acc = np.zeros((nc, 2))
        self.dacc_dq = np.zeros((nc, 2, nv))
        self.dacc_dv = np.zeros((nc, 2, nv))
        self._point = [(m.frames[fid].parentJoint, m.frames[fid].placement.copy())
                       for fid in robot.contact_frame_ids]
        # rotational chain of every contact point: v indices and joint ids
        self._chains = []
        for fid in robot.contact_frame_ids:
            jid = m.frames[fid].parentJoint
            joints = []
            while jid > 0:
                joints.append(jid)
                jid = m.parents[jid]
            joints = joints[::-1]  # root first
            vidx, jids = [], []
            for j in joints:
                if m.joints[j].shortname() == "JointModelRY":  # prismatic base dofs add nothing
                    vidx.append(m.joints[j].idx_v)
                    jids.append(j)
            k = len(vidx)
            vidx = np.array(vidx)
            deeper = np.maximum.outer(np.arange(k), np.arange(k)).ravel()
            flat = (vidx[:, None] * nv + vidx[None, :]).ravel()
            self._chains.append((vidx, flat, deeper))
        # symmetric fill of M from Pinocchio's upper triangle
        iu = np.arange(nv)
        self._sym = np.where(iu[:, None] <= iu[None, :], iu[:, None] * nv + iu[None, :],
                             iu[None, :] * nv + iu[:, None]).ravel()

    # ------------------------------------------------------------ helpers
    def _jtf_dq(self, c: int, Jc: np.ndarray, f: np.ndarray, out: np.ndarray, sign: float):
        """out += sign * d(J_c^T f)/dq for a world force f at contact c.

        Uses J_c's rotational columns, ``J_c[:, k] = (p_z - o_kz, -(p_x - o_kx))``,
        so ``-(p - o_k) . f = J_c[z, k] f_x - J_c[x, k] f_z``.
        """
        vidx, flat, deeper = self._chains[c]
        w = Jc[1, vidx] * f[0] - Jc[0, vidx] * f[1]
        out.ravel()[flat] += sign * w[deeper]

    # --------------------------------------------------------------- calc
    def calc(self, q, v, a, u, f) -> "NodeTerms":
        """Evaluate every per-node term at (q, v, a, u, f); f is (nc, 2) world forces."""
        m, d = self.robot.model, self.data
        pin.computeRNEADerivatives(m, d, q, v, a)
        self.res[:] = d.tau
        self.res -= self.B @ u
        self.d_q[:] = d.dtau_dq
        self.d_v[:] = d.dtau_dv
        self.d_a.ravel()[:] = d.M.ravel()[self._sym]
        pin.computeForwardKinematicsDerivatives(m, d, q, v, a)
        pin.updateFramePlacements(m, d)
        for c, fid in enumerate(self.robot.contact_frame_ids):
            Jc = pin.getFrameJacobian(m, d, fid, LWA)[_XZ]
            self.J[c] = Jc
            self.pos[c] = d.oMf[fid].translation[_XZ]
            # the point-velocity derivative of the frame origin (LWA). Note:
            # getFrameVelocityDerivatives(LWA) differentiates a different
            # quantity (its linear part misses the frame's rotation term).
            jid, placement = self._point[c]
            dvq, _ = pin.getPointVelocityDerivatives(m, d, jid, placement, LWA)
            self.dvel_dq[c] = dvq[_XZ]
            if self.with_acceleration:
                # classical acceleration J a + dJ v of the point and its derivatives
                _, daq, dav, _ = pin.getPointClassicAccelerationDerivatives(m, d, jid, placement, LWA)
                self.dacc_dq[c] = daq[_XZ]
                self.dacc_dv[c] = dav[_XZ]
                self.acc[c] = pin.getFrameClassicalAcceleration(m, d, fid, LWA).linear[_XZ]
            self.vel[c] = Jc @ v
            fc = f[c]
            self.res -= Jc.T @ fc
            self.d_f[c] = -Jc.T
            if fc[0] != 0.0 or fc[1] != 0.0:
                self._jtf_dq(c, Jc, fc, self.d_q, -1.0)
        return self

    def impact(self, q, dv, impulses: dict):
        """Impact residual ``M(q) dv - sum_e J_e^T dF_e`` and derivatives.

        Parameters
        ----------
        q, dv : (nv,)
            Pre-impact configuration and velocity jump ``v+ - v-``.
        impulses : dict {contact index: (2,) world impulse}

        Returns
        -------
        res (nv,), d_q (nv, nv), d_dv (nv, nv) (= M), d_F dict {c: (nv, 2)}
        """
        m, d = self.robot.model_no_gravity, self.data_ng
        zero = np.zeros(m.nv)
        pin.computeRNEADerivatives(m, d, q, zero, dv)
        res = d.tau.copy()
        d_q = d.dtau_dq.copy()
        M = d.M.ravel()[self._sym].reshape(m.nv, m.nv)
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        d_F = {}
        for c, F in impulses.items():
            fid = self.robot.contact_frame_ids[c]
            Jc = pin.getFrameJacobian(m, d, fid, LWA)[_XZ]
            F = np.asarray(F, float)
            res -= Jc.T @ F
            d_F[c] = -Jc.T
            self._jtf_dq(c, Jc, F, d_q, -1.0)
        return res, d_q, M, d_F

    def com_x(self, q):
        """Centre-of-mass x and its gradient (nv,)."""
        m, d = self.robot.model, self.data
        Jc = pin.jacobianCenterOfMass(m, d, q)
        return float(d.com[0][0]), Jc[0].copy()
