"""GaitNLP: the hybrid trajectory optimisation of Eq. 12 for cyipopt.

Modes by bounds (Eqs. 13-15). Every node of every domain has the same
variables and the same rows; a contact point's mode only sets bounds:

=========  ==================  ===========  ===================  ============
mode       lam_n, lam_x-/+     Phi row      gamma (t, n)         cone row
=========  ==================  ===========  ===================  ============
active     >= 0                = 0          = 0                  >= 0
inactive   = 0                 >= 0         free                 free
guard      = 0                 = 0          t free, n <= 0       free
=========  ==================  ===========  ===================  ============

Transcription ("endpoint", the default) — which active rows are imposed. An
equality row that other rows imply exactly makes the equality Jacobian
rank-deficient at feasible points, and IPOPT then spends its iterations on
inertia correction. So, for an active point:

* at interval midpoints (odd local node index) Phi and the normal gamma are
  left free: along a Hermite-Simpson interval the cubic q(t) is fixed by
  (q, v) at its two ends, so a contact coordinate that is linear in q (a flat
  foot's sole angle) is zero at the midpoint, with zero rate, exactly when it
  is zero with zero rate at both ends; for a nonlinear one the midpoint rows
  are implied up to the collocation error. The tangential gamma stays imposed
  at every node: there is no tangential position row, and with the tangential
  velocity zero at the two ends only, the point could slide between them
  (measured: 1.3 m of sliding in a converged gait before this rule);
* at the first node of a domain, Phi is free if the point was in contact at
  the previous domain's last node (q is continuous), and gamma too if the
  transition has no impact (v is continuous);
* on a body with two active points whose velocity rows are both imposed (a
  flat foot), the second point's tangential gamma is free: the tangential
  velocities of heel and toe are equal when the sole lies on the surface,
  so that row is implied; the second point then takes no tangential impulse.

``"literal"`` imposes Phi = 0 and gamma = 0 at every node of every active
point, as Eq. 13 reads (kept to measure the difference).
"""
from __future__ import annotations

import numpy as np

from ..hybrid import ACTIVE, GUARD, INACTIVE, ContactSequence, heel_toe_walking
from ..model import RobotModel, load_amber3
from ..terms import NodeTerms
from ..terrain import as_terrain
from . import blocks as B
from .evaluation import Evaluator
from .layout import Layout
from .settings import Settings

INF = np.inf


def check_nodes(nodes, ndom):
    """``nodes`` as a tuple of ``ndom`` odd integers >= 3, or an error naming ``nodes``."""
    try:
        nodes = tuple(int(k) for k in nodes)
    except Exception:
        raise TypeError(f"nodes: expected a tuple of odd integers, got {nodes!r}") from None
    if len(nodes) != ndom:
        raise ValueError(f"nodes: the sequence has {ndom} domains, got {len(nodes)} node counts {nodes!r}")
    for k in nodes:
        if k < 3 or k % 2 == 0:
            raise ValueError(f"nodes: every node count must be odd and >= 3, got {nodes!r}")
    return nodes


class GaitNLP:
    """The hybrid NLP of one periodic step, in cyipopt's problem protocol.

    Parameters
    ----------
    terrain : Terrain
        ``Flat()``, ``Ramp(alpha)``, ...
    nodes : tuple of odd int, default (21, 21, 21, 5)
        Collocation nodes per domain.
    robot : RobotModel, optional
        Default ``load_amber3()``.
    sequence : ContactSequence, optional
        Default :func:`amber_opt.hybrid.heel_toe_walking` (Fig. 2).
    **settings
        See :class:`amber_opt.nlp.Settings`.

    Attributes
    ----------
    n, m : int
        Number of variables and constraints.
    lb, ub, cl, cu : np.ndarray
    layout : Layout
        Where each variable lives (documented in :mod:`amber_opt.nlp.layout`).
    blocks : list of Block
        The constraint blocks, in row order.
    simpson_factors : np.ndarray (N,)
        Simpson weight factors c_k of Eq. 10 at every node (w_k = c_k dt_n).
    evaluator : Evaluator
        Fills the evaluation data (:class:`~amber_opt.nlp.evaluation.EvalData`) at an x;
        the blocks read nothing else.
    """

    def __init__(self, terrain, nodes=(21, 21, 21, 5), robot: RobotModel | None = None,
                 sequence: ContactSequence | None = None, **settings):
        self.terrain = as_terrain(terrain)
        self.robot = robot if robot is not None else load_amber3()
        if not isinstance(self.robot, RobotModel):
            raise TypeError(f"robot: expected a RobotModel, got {type(self.robot).__name__}")
        seq = sequence if sequence is not None else heel_toe_walking()
        if tuple(seq.contact_names) != tuple(self.robot.contact_frames):
            raise ValueError(f"sequence: contact names {seq.contact_names} do not match the robot's "
                             f"{self.robot.contact_frames}")
        self.nodes = check_nodes(nodes, len(seq))
        self.seq = seq.with_nodes(self.nodes)
        self.settings = Settings.from_kwargs(**settings)
        if self.settings.pitch_range is None:  # the paper's rule for this terrain
            self.settings.pitch_range = tuple(self.terrain.default_pitch_range())
        if len(self.settings.min_duration) != len(seq):
            raise ValueError(f"min_duration: expected {len(seq)} values, got {self.settings.min_duration!r}")
        if self.settings.anchor not in self.robot.contact_frames:
            raise ValueError(f"anchor: unknown contact point {self.settings.anchor!r}")
        r = self.robot
        self.index1 = self.settings.transcription == "index1"
        self.terms = NodeTerms(r, with_acceleration=self.index1)
        self.t, self.nvec = self.terrain.frame()
        self._impulse_points = self._find_impulse_points()
        self.layout = L = Layout(r.nq, r.nv, r.nu, r.nc, self.nodes, self._impulse_points,
                                 power_slacks=2 if self.settings.power == "split" else 1)
        self.n = L.n
        masks = self._probe_masks()
        self.masks = masks
        nd = len(self.seq)
        self.blocks = [B.Collocation(L), B.Dynamics(L, masks, self.t, self.nvec),
                       B.FrictionCone(L, self.settings.mu), B.ContactDistance(L, masks, self.terrain),
                       B.ContactVelocity(L, masks, self.t, self.nvec),
                       B.PowerSplit(L, r.actuated) if self.settings.power == "split" else B.PowerSlack(L, r.actuated)]
        if self.index1:
            self.blocks.append(B.ContactAcceleration(L, masks, self.t, self.nvec))
        def fractions(k):  # k evenly spaced interior points of [0, 1]
            return tuple((i + 1) / (k + 1) for i in range(k))
        mid = None
        if self.settings.midpoint_clearance:
            mid = B.MidpointDistance(L, masks, self.terrain, fractions=fractions(self.settings.midpoint_samples))
            self.blocks.append(mid)
        if not self.terrain.planar and self.settings.sole_points > 0:
            self.blocks.append(B.SoleClearance(L, masks, self.terrain, r.feet,
                                               fractions=fractions(self.settings.sole_points), mid=mid))
        for n in range(nd):
            nxt = self.seq.next_domain(n)
            periodic = self.seq.transitions[n].relabel
            perm = r.relabel.q_perm if periodic else np.arange(r.nq)
            self.blocks.append(B.Transition(L, n, nxt, perm, self._impulse_points[n], masks,
                                            self.terrain, self.t, self.nvec, periodic))
        self.blocks.append(B.Anchor(L, r.contact_frames.index(self.settings.anchor), masks))
        # blocks the evaluation needs by role, found once (not on every callback)
        self._impact_blocks = {b.n: b for b in self.blocks if isinstance(b, B.Transition) and b.impact}
        self._mid_block = next((b for b in self.blocks if isinstance(b, B.MidpointDistance)), None)
        self.simpson_factors = self._simpson()
        self.evaluator = Evaluator(L, r, self.t, self.nvec, midpoints=self._mid_block,
                                   impacts=self._impact_blocks, with_acceleration=self.index1)
        # global pattern, once
        rows, cols, self.row_offsets = [], [], {}
        off = 0
        for blk in self.blocks:
            jr, jc = blk.pattern()
            rows.append(np.asarray(jr) + off); cols.append(np.asarray(jc))
            self.row_offsets[blk.name] = (off, off + blk.rows)
            off += blk.rows
        self.m = off
        self._rows = np.concatenate(rows).astype(np.int64)
        self._cols = np.concatenate(cols).astype(np.int64)
        self.nnz = len(self._rows)
        self._bounds()
        # rows with no finite bound constrain nothing: every block keeps them (same
        # rows in every domain), but IPOPT is given only the bounded ones
        self._cl_all, self._cu_all = self.cl, self.cu
        self.m_all = self.m
        self._keep = np.isfinite(self._cl_all) | np.isfinite(self._cu_all)
        self._keep_nz = self._keep[self._rows]
        new_index = np.cumsum(self._keep) - 1
        self._rows_all, self._cols_all = self._rows, self._cols
        self._rows = new_index[self._rows_all[self._keep_nz]]
        self._cols = self._cols_all[self._keep_nz]
        self.cl, self.cu = self._cl_all[self._keep], self._cu_all[self._keep]
        self.m = int(self._keep.sum())
        self.nnz = len(self._rows)
        self._E = None

    # ------------------------------------------------------------ structure
    def _find_impulse_points(self):
        """Per transition: contact indices that take an impulse (points in contact
        right after a strike), in the labelling of the pre-impact state."""
        r, seq = self.robot, self.seq
        out = []
        for n, tr in enumerate(seq.transitions):
            if not tr.impact:
                out.append(()); continue
            nxt = seq.next_domain(n)
            names = seq.domains[nxt].active
            idx = [r.contact_frames.index(p) for p in names]
            if tr.relabel:  # next domain is labelled after the swap
                idx = [int(r.relabel.contact_perm[i]) for i in idx]
            out.append(tuple(sorted(idx)))
        return tuple(out)

    def _probe_masks(self, probes=4):
        """Structural nonzeros of the per-node derivatives, from seeded random states."""
        r, T = self.robot, self.terms
        rng = np.random.default_rng(12345)
        nv, nc = r.nv, r.nc
        mk = {k: np.zeros(s, bool) for k, s in dict(dq=(nv, nv), dv=(nv, nv), da=(nv, nv),
                                                     dlam=(nv, 3 * nc), J=(nc, nv), dvel_dq=(nc, nv),
                                                     imp_dq=(nv, nv), com=(nv,), dacc_dq=(nc, nv),
                                                     dacc_dv=(nc, nv)).items()}
        for _ in range(probes):
            q = rng.uniform(-1, 1, r.nq); v = rng.normal(size=nv); a = rng.normal(size=nv)
            u = rng.normal(size=r.nu); f = rng.normal(size=(nc, 2)) * 50
            T.calc(q, v, a, u, f)
            mk["dq"] |= T.d_q != 0; mk["dv"] |= T.d_v != 0; mk["da"] |= T.d_a != 0
            for c in range(nc):
                dl = self._dlam_point(T.d_f[c])
                mk["dlam"][:, 3 * c:3 * c + 3] |= dl != 0
                mk["J"][c] |= np.any(T.J[c] != 0, axis=0)
                mk["dvel_dq"][c] |= np.any(T.dvel_dq[c] != 0, axis=0)
                mk["dacc_dq"][c] |= np.any(T.dacc_dq[c] != 0, axis=0)
                mk["dacc_dv"][c] |= np.any(T.dacc_dv[c] != 0, axis=0)
            res, dq, M, dF = T.impact(q, rng.normal(size=nv), {c: rng.normal(size=2) for c in range(nc)})
            mk["imp_dq"] |= dq != 0
            mk["com"] |= T.com_x(q)[1] != 0
        mk["du"] = r.B != 0
        return mk

    def _dlam_point(self, dfc):
        """d res / d (lam_n, lam_x-, lam_x+) from d res / d f_world (..., 2) -> (..., 3)."""
        dn = dfc @ self.nvec
        dt = dfc @ self.t
        return np.stack([dn, -dt, dt], axis=-1)

    # --------------------------------------------------------------- bounds
    def _bounds(self):
        r, L, s, seq = self.robot, self.layout, self.settings, self.seq
        lb = np.full(self.n, -INF)
        ub = np.full(self.n, INF)
        idx = L.idx
        nq, nv, nc, nu = r.nq, r.nv, r.nc, r.nu
        # configuration
        qlo = r.q_lower.copy(); qhi = r.q_upper.copy()
        qlo[0], qhi[0] = s.base_x; qlo[1], qhi[1] = s.base_z; qlo[2], qhi[2] = s.pitch_range
        # base_z is above the ground: widen it by the terrain's height range over
        # x in [-0.5, 1.5] m, a step's reach (nothing changes on flat ground)
        h_lo, h_hi = self.terrain.height_range(-0.5, 1.5)
        qlo[1] += min(0.0, h_lo); qhi[1] += max(0.0, h_hi)
        lb[idx(L.sl_q)] = qlo; ub[idx(L.sl_q)] = qhi
        vmax = r.velocity_limit.copy()
        if s.joint_speed is not None:
            vmax[3:] = s.joint_speed
        vmax[0] = vmax[1] = s.base_speed; vmax[2] = s.pitch_rate
        lb[idx(L.sl_v)] = -vmax; ub[idx(L.sl_v)] = vmax
        lb[idx(L.sl_a)] = -s.accel_max; ub[idx(L.sl_a)] = s.accel_max
        umax = r.torque_limit if s.torque_max is None else np.full(nu, s.torque_max)
        lb[idx(L.sl_u)] = -umax; ub[idx(L.sl_u)] = umax
        pmax = umax * vmax[r.actuated]
        lb[idx(L.sl_s)] = 0.0; ub[idx(L.sl_s)] = np.repeat(pmax, L.power_slacks)
        self.umax, self.vmax = umax, vmax
        fmax = s.force_max * r.weight
        # contact modes and transcription
        lam = idx(L.sl_lam).reshape(L.N, nc, 3)
        gam = idx(L.sl_gam).reshape(L.N, nc, 2)
        phi_lo = np.zeros((L.N, nc)); phi_hi = np.zeros((L.N, nc))
        cone_lo = np.zeros((L.N, nc)); cone_hi = np.full((L.N, nc), INF)
        acc_lo = np.full((L.N, nc, 2), -INF); acc_hi = np.full((L.N, nc, 2), INF)
        vel_lo = np.zeros((L.N, nc, 2)); vel_hi = np.zeros((L.N, nc, 2))
        self.modes = np.empty((L.N, nc), dtype=object)
        self.imposed = np.zeros((L.N, nc, 3), bool)  # (phi, gamma_t, gamma_n) equality imposed
        free_t_first = {}  # (domain, c) -> tangential gamma freed at first node (flat foot)
        bodies = r.contact_body
        for n, nodes in enumerate(L.domain_nodes):
            M = len(nodes)
            prev = (n - 1) % len(seq)
            prev_tr = seq.transitions[prev]
            for k, g in enumerate(nodes):
                for c, name in enumerate(r.contact_frames):
                    mode = seq.mode(n, name, last_node=(k == M - 1))
                    self.modes[g, c] = mode
                    if mode == ACTIVE:
                        lb[lam[g, c]] = 0.0
                        ub[lam[g, c]] = [fmax, s.mu * fmax, s.mu * fmax]
                        imp_phi = imp_t = imp_n = True
                        if s.transcription == "index1":
                            # velocity only right after a strike (impulse points); position
                            # only at guards (not active mode); bands elsewhere
                            imp_phi = False
                            after_strike = k == 0 and prev_tr.impact
                            imp_t = imp_n = after_strike
                        if s.transcription == "endpoint":
                            if k % 2 == 1:
                                imp_phi = imp_n = False
                            if k == 0:
                                cp = c
                                if prev_tr.relabel:
                                    cp = int(r.relabel.contact_perm[c])
                                was = seq.mode(prev, r.contact_frames[cp], last_node=True)
                                if was in (ACTIVE, GUARD):
                                    imp_phi = False
                                    if not prev_tr.impact:
                                        imp_t = imp_n = False
                        self.imposed[g, c] = (imp_phi, imp_t, imp_n)
                    else:
                        lb[lam[g, c]] = 0.0; ub[lam[g, c]] = 0.0
                        cone_lo[g, c] = -INF
                        if mode == INACTIVE:
                            phi_hi[g, c] = INF
                        else:
                            self.imposed[g, c, 0] = True
                # flat foot: two active points on one body with imposed velocity rows
                if s.transcription in ("endpoint", "index1"):
                    for c2 in range(nc):
                        for c1 in range(c2):
                            if (bodies[c1] == bodies[c2] and self.imposed[g, c1, 1] and self.imposed[g, c2, 1]):
                                self.imposed[g, c2, 1] = False
                                if k == 0:
                                    free_t_first[(n, c2)] = True
                # the second active point of a flat foot (for its acceleration row)
                flat_second = [any(bodies[c1] == bodies[c] and self.modes[g, c1] == ACTIVE for c1 in range(c))
                               and self.modes[g, c] == ACTIVE for c in range(nc)]
                for c in range(nc):
                    mode = self.modes[g, c]
                    gm = s.gamma_max
                    lb[gam[g, c]] = -gm; ub[gam[g, c]] = gm
                    if mode == ACTIVE:
                        if self.imposed[g, c, 1]:
                            lb[gam[g, c, 0]] = ub[gam[g, c, 0]] = 0.0
                        if self.imposed[g, c, 2]:
                            lb[gam[g, c, 1]] = ub[gam[g, c, 1]] = 0.0
                        if s.transcription == "index1":
                            bp, bv = s.band_position, s.band_velocity
                            phi_lo[g, c], phi_hi[g, c] = -bp, bp
                            for j in (0, 1):
                                if not self.imposed[g, c, 1 + j]:
                                    lb[gam[g, c, j]], ub[gam[g, c, j]] = -bv, bv
                            acc_lo[g, c] = 0.0; acc_hi[g, c] = 0.0
                            if flat_second[c]:
                                acc_lo[g, c, 0], acc_hi[g, c, 0] = -INF, INF
                        elif not self.imposed[g, c, 0]:
                            phi_lo[g, c] = -INF; phi_hi[g, c] = INF
                    elif mode == GUARD:
                        ub[gam[g, c, 1]] = 0.0
                    # Eq. 14 (and Eq. 15's tangential part) leave gamma unbounded: the row
                    # gamma - J v = 0 then only defines gamma and constrains nothing else
                    if s.unbounded_velocity == "drop":
                        for j, fr in ((0, mode in (INACTIVE, GUARD)), (1, mode == INACTIVE)):
                            if fr:
                                lb[gam[g, c, j]] = ub[gam[g, c, j]] = 0.0
                                vel_lo[g, c, j], vel_hi[g, c, j] = -INF, INF
        # time steps
        lo, hi = s.dt_bounds
        for n, M in enumerate(self.nodes):
            intervals = (M - 1) // 2
            lb[L.dt_idx[n]] = max(lo, s.min_duration[n] / intervals)
            ub[L.dt_idx[n]] = hi
            if lb[L.dt_idx[n]] >= hi:
                raise ValueError(f"min_duration: domain {n + 1} needs dt >= {lb[L.dt_idx[n]]:g} above dt_bounds[1]={hi}")
        # impulses
        for n, imp in enumerate(L.imp_idx):
            nxt = seq.next_domain(n)
            for c, (it, inn) in imp.items():
                lb[it], ub[it] = -s.impulse_max, s.impulse_max
                lb[inn], ub[inn] = 0.0, s.impulse_max
                c_next = c
                if seq.transitions[n].relabel:
                    c_next = int(np.nonzero(r.relabel.contact_perm == c)[0][0])
                if free_t_first.get((nxt, c_next)):
                    lb[it] = ub[it] = 0.0
        # COM travel d >= d_min (Eq. 8); where the terrain fixes the step run (stairs)
        # d equals it on a periodic gait, so d_min above the run would be infeasible
        run = self.terrain.step_run
        self.d_lower = s.d_min if run is None else min(s.d_min, 0.9 * run)
        lb[L.d_idx], ub[L.d_idx] = self.d_lower, s.travel_max
        self.lb, self.ub = lb, ub
        # constraint bounds, block by block
        cl, cu = [], []
        for blk in self.blocks:
            lo_, hi_ = blk.cl.copy(), blk.cu.copy()
            if isinstance(blk, B.FrictionCone):
                lo_, hi_ = cone_lo.ravel(), cone_hi.ravel()
            elif isinstance(blk, B.ContactDistance):
                lo_, hi_ = phi_lo.ravel(), phi_hi.ravel()
            elif isinstance(blk, B.ContactVelocity):
                lo_, hi_ = vel_lo.ravel(), vel_hi.ravel()
            elif isinstance(blk, B.ContactAcceleration):
                lo_, hi_ = acc_lo.ravel(), acc_hi.ravel()
            elif isinstance(blk, B.MidpointDistance):
                # >= 0 where the point is in contact at neither node; where it is
                # active at a node, >= -band (index1) or free (exact transcriptions)
                a, b_ = blk.pairs[:, 0], blk.pairs[:, 1]
                act = (self.modes[a] == ACTIVE) | (self.modes[b_] == ACTIVE)
                lo_act = -s.band_position if self.index1 else -INF
                lo_ = np.where(act, lo_act, 0.0).ravel(); hi_ = np.full(blk.rows, INF)
            elif isinstance(blk, B.SoleClearance):
                lo_act = -s.band_position if self.index1 else -INF
                c_feet = [list(f) for f in blk.feet]
                nb = len(blk.b)

                def act_rows(active):  # active: (K, nc) bool -> (K * nf * nb,)
                    A = np.stack([active[:, f].any(axis=1) for f in c_feet], axis=1)  # (K, nf)
                    return np.repeat(A[..., None], nb, axis=2).ravel()
                parts = [act_rows(self.modes == ACTIVE)]
                if blk.mid is not None:
                    a, b_ = blk.mid.pairs[:, 0], blk.mid.pairs[:, 1]
                    parts.append(act_rows((self.modes[a] == ACTIVE) | (self.modes[b_] == ACTIVE)))
                lo_ = np.where(np.concatenate(parts), lo_act, 0.0); hi_ = np.full(blk.rows, INF)
            cl.append(lo_); cu.append(hi_)
        self.cl, self.cu = np.concatenate(cl), np.concatenate(cu)

    # ----------------------------------------------------------- evaluation
    def _eval(self, x, deriv: bool):
        """The evaluation data at x (:class:`EvalData`), cached for the last x."""
        x = np.asarray(x, dtype=float)
        if self._E is not None and (self._E.deriv or not deriv) and np.array_equal(x, self._E.x):
            return self._E
        self._E = self.evaluator(x, deriv)
        return self._E

    # ---------------------------------------------------- cyipopt protocol
    def _simpson(self):
        """Simpson weight factors c_k (w_k = c_k dt_n), Eq. 10, for every node."""
        out = np.empty(self.layout.N)
        for n, nodes in enumerate(self.layout.domain_nodes):
            M = len(nodes)
            c = np.where(np.arange(M) % 2 == 1, 2.0 / 3.0, 1.0 / 3.0)
            c[0] = c[-1] = 1.0 / 6.0
            out[nodes] = c
        return out

    def energy(self, x):
        """sum_n J_n (Eq. 9): Simpson integral of the power slacks (J)."""
        x = np.asarray(x, float)
        L = self.layout
        S = L.node_view(x)[:, L.sl_s].sum(axis=1)
        dt = x[L.dt_idx][L.node_domain]
        return float(np.sum(self.simpson_factors * dt * S))

    def objective(self, x):
        """Cost of transport, Eq. 11: energy / (m g d)."""
        x = np.asarray(x, float)
        return self.energy(x) / (self.robot.weight * x[self.layout.d_idx])

    def gradient(self, x):
        x = np.asarray(x, float)
        L = self.layout
        mgd = self.robot.weight * x[L.d_idx]
        g = np.zeros(self.n)
        dt = x[L.dt_idx][L.node_domain]
        S = L.node_view(x)[:, L.sl_s].sum(axis=1)
        g[L.idx(L.sl_s)] = (self.simpson_factors * dt / mgd)[:, None]
        for n, nodes in enumerate(L.domain_nodes):
            g[L.dt_idx[n]] = np.sum(self.simpson_factors[nodes] * S[nodes]) / mgd
        g[L.d_idx] = -self.energy(x) / (mgd * x[L.d_idx])
        return g

    def constraints_all(self, x):
        """Every block's rows, bounded or not (``row_offsets`` index into this)."""
        E = self._eval(x, deriv=False)
        return np.concatenate([blk.values(E) for blk in self.blocks])

    def jacobian_all(self, x):
        """Values of the full pattern ``jacobianstructure_all()``."""
        E = self._eval(x, deriv=True)
        return np.concatenate([blk.jac(E) for blk in self.blocks])

    def jacobianstructure_all(self):
        return self._rows_all, self._cols_all

    def bounds_all(self):
        """(cl, cu) of every block row."""
        return self._cl_all, self._cu_all

    def constraints(self, x):
        """The bounded rows (what IPOPT sees), in block order."""
        return self.constraints_all(x)[self._keep]

    def jacobianstructure(self):
        return self._rows, self._cols

    def jacobian(self, x):
        return self.jacobian_all(x)[self._keep_nz]

    # ------------------------------------------------------------- helpers
    def unpack(self, x):
        """Named per-domain views of x (see :meth:`Layout.unpack`)."""
        return self.layout.unpack(x)

    def random_guess(self, seed: int = 0, kind: str = "rand") -> np.ndarray:
        """A random initial guess inside the bounds, from a recorded seed.

        ``kind="rand"``: every variable drawn as MATLAB's ``rand()`` would, U[0, 1),
        then clipped into its bounds (the paper's study, Sec. V-C).
        ``kind="uniform"``: uniform over each variable's bound box, with
        infinite or wide bounds narrowed to a typical range.
        ``kind="structured"``: random but consistent (:mod:`amber_opt.nlp.guess`).
        """
        rng = np.random.default_rng(seed)
        lb, ub = self.lb, self.ub
        if kind == "rand":
            x = rng.random(self.n)
        elif kind == "structured":
            from .guess import structured_guess
            return structured_guess(self, rng)
        elif kind == "uniform":
            lo = np.where(np.isfinite(lb), lb, -1.0)
            hi = np.where(np.isfinite(ub), ub, 1.0)
            x = lo + rng.random(self.n) * (hi - lo)
        else:
            raise ValueError(f"kind: expected 'rand', 'uniform' or 'structured', got {kind!r}")
        return np.clip(x, lb, ub)

    def scaling(self, kind: str = "basic"):
        """Typical magnitudes for IPOPT's user scaling: (obj, x_scaling, g_scaling).

        ``kind="basic"``: the sizes below. ``kind="band"``: also scale the
        contact distance and acceleration rows and the gammas of the index1
        transcription by their drift bands, so a band is O(1) for IPOPT.

        IPOPT works with ``x_scaling * x`` and ``g_scaling * g``: we divide each
        variable and row by its typical size (forces by m g, torques by 20 N m,
        time steps by 0.02 s, ...), so that scaled quantities are O(1).
        """
        L, r = self.layout, self.robot
        mg = r.weight
        xs = np.ones(self.n)
        typ = [(L.sl_q, 1.0), (L.sl_v, 1.0), (L.sl_a, 10.0), (L.sl_u, 20.0), (L.sl_lam, mg),
               (L.sl_gam, 1.0), (L.sl_s, 20.0)]
        for sl, t in typ:
            xs[L.idx(sl)] = 1.0 / t
        xs[L.dt_idx] = 1.0 / 0.02
        for imp in L.imp_idx:
            for it, inn in imp.values():
                xs[[it, inn]] = 1.0 / (0.1 * mg)
        gs = np.ones(self.m)
        rowtyp = {"dynamics": 0.1 * mg, "friction_cone": mg, "power_slack": 20.0, "power_split": 20.0}
        for b in self.blocks:
            o0, o1 = self.row_offsets[b.name]
            if b.name in rowtyp:
                gs[o0:o1] = 1.0 / rowtyp[b.name]
            elif isinstance(b, B.Transition) and b.impact:
                gs[o0 + b.v_row0:o0 + b.v_row0 + r.nv] = 1.0 / (0.1 * mg * 0.1)
        if kind == "band" and self.index1:
            st = self.settings
            o0, o1 = self.row_offsets["contact_distance"]
            gs[o0:o1] = 1.0 / (10 * st.band_position)
            xs[L.idx(L.sl_gam)] = 1.0 / (10 * st.band_velocity)
            o0, o1 = self.row_offsets["contact_velocity"]
            gs[o0:o1] = 1.0 / (10 * st.band_velocity)
        elif kind not in ("basic", "band"):
            raise ValueError(f"scaling: expected 'basic' or 'band', got {kind!r}")
        return 10.0, xs, gs

    def summary(self) -> dict:
        """Sizes of the NLP, counted as IPOPT sees them (fixed variables removed)."""
        free = int(np.sum(self.lb < self.ub))
        cl, cu = self._cl_all, self._cu_all
        eq = cl == cu
        finite = np.isfinite(cl) | np.isfinite(cu)
        ineq = (~eq) & finite
        free_rows = ~finite
        # nonzeros in free columns only
        fixed = self.lb == self.ub
        nnz_free = int(np.sum(~fixed[self._cols_all] & finite[self._rows_all]))
        rows_per_block = {b.name: b.rows for b in self.blocks}
        rows_per_block_bounded = {b.name: int(finite[slice(*self.row_offsets[b.name])].sum()) for b in self.blocks}
        m_eff = int(eq.sum() + ineq.sum())
        return dict(
            variables=self.n, free_variables=free, constraints=m_eff,
            equality=int(eq.sum()), inequality=int(ineq.sum()), unbounded_rows=int(free_rows.sum()),
            nonzeros=len(self._rows_all), nonzeros_ipopt=self.nnz, nonzeros_free=nnz_free, density=nnz_free / max(1, free * m_eff),
            domains=len(self.nodes), nodes=list(self.nodes), rows_per_block=rows_per_block,
            rows_per_block_bounded=rows_per_block_bounded,
        )
