"""GaitNLP: the hybrid trajectory optimisation of Eq. 12 for cyipopt.

The problem only assembles; each piece of the paper lives in its own room:

* :mod:`.layout`: the free vector X of Eq. 12, and :mod:`.variables`: its bounds;
* :mod:`.schedule`: the contact modes of every node compiled from the
  contact sequence (Eqs. 13-15: modes by bounds, and which rows each
  transcription imposes);
* :mod:`.assembly`: which blocks, in row order, and their rows stacked;
* :mod:`.blocks`: one module per family of constraints (Eqs. 3, 4, 7-8,
  9-11, 13-16), each owning its pattern, bounds and scale;
* :mod:`.cost`: the cost of transport (Eqs. 9-11);
* :mod:`.evaluation`: the model terms of one x, all nodes at once.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..hybrid import CONTACT_ROLES, ContactSequence, sequence_for
from ..model import RobotModel, load_amber3
from ..terms import NodeTerms
from ..hermite_simpson import between_points
from ..terrain import as_terrain
from .assembly import LIMIT_FRACTIONS, make_blocks, stack_rows  # noqa: F401  (LIMIT_FRACTIONS: public here)
from .blocks import BetweenNodeDynamics, MidpointDistance, Transition
from .cost import CostOfTransport, ImpactLoss, Smoothing
from .evaluation import Evaluator, structural_masks
from .layout import Layout
from .schedule import compile_schedule, impulse_points
from .settings import Settings
from .variables import variable_bounds, variable_scale


#: most collocation nodes per domain (the NLP's memory grows with them; 201 is ten times the paper's)
MAX_NODES = 201


def check_nodes(nodes, ndom):
    """``nodes`` as a tuple of ``ndom`` odd integers in [3, MAX_NODES], or an error naming ``nodes``."""
    try:
        nodes = tuple(int(k) for k in nodes)
    except Exception:
        raise TypeError(f"nodes: expected a tuple of odd integers, got {nodes!r}") from None
    if len(nodes) != ndom:
        raise ValueError(f"nodes: the sequence has {ndom} domains, got {len(nodes)} node counts {nodes!r}")
    for k in nodes:
        if k < 3 or k % 2 == 0:
            raise ValueError(f"nodes: every node count must be odd and >= 3, got {nodes!r}")
        if k > MAX_NODES:
            raise ValueError(f"nodes: at most {MAX_NODES} nodes per domain, got {nodes!r}")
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
        Default :func:`amber_opt.hybrid.sequence_for` the robot: Fig. 2's heel-toe sequence in its contact names.
    **settings
        See :class:`amber_opt.nlp.Settings`.

    Attributes
    ----------
    n, m : int
        Number of variables and of the constraints IPOPT sees (rows with a bound).
    lb, ub, cl, cu : np.ndarray
    layout : Layout
        Where each variable lives (documented in :mod:`amber_opt.nlp.layout`).
    schedule : ContactSchedule
        Modes and imposed rows of every node and point (:mod:`amber_opt.nlp.schedule`).
    modes : (N, nc) array of str
        ``schedule.modes``.
    blocks : list of Block
        The constraint blocks, in row order; ``row_offsets[name]`` their rows.
    cost : CostOfTransport
        Eq. 11 on x.
    simpson_factors : np.ndarray (N,)
        Simpson weight factors c_k of Eq. 10 at every node (w_k = c_k dt_n).
    evaluator : Evaluator
        Fills the evaluation data (:class:`~amber_opt.nlp.evaluation.EvalData`) at an x;
        the blocks read nothing else.
    """

    def __init__(self, terrain, nodes=(21, 21, 21, 5), robot: RobotModel | None = None,
                 sequence: ContactSequence | None = None, **settings):
        self.terrain = as_terrain(terrain)
        self.robot = r = robot if robot is not None else load_amber3()
        if not isinstance(r, RobotModel):
            raise TypeError(f"robot: expected a RobotModel, got {type(r).__name__}")
        seq = sequence if sequence is not None else sequence_for(r)
        if tuple(seq.contact_names) != tuple(r.contact_frames):
            raise ValueError(f"sequence: contact names {seq.contact_names} do not match the robot's "
                             f"{r.contact_frames}")
        self.nodes = check_nodes(nodes, len(seq))
        self.seq = seq.with_nodes(self.nodes)
        # the robot's own settings (RobotModel.settings) under the caller's
        self.settings = s = Settings.from_kwargs(**{**r.settings, **settings}).for_terrain(self.terrain)
        # per-domain settings of one step repeat over a sequence of several (two_step_walking)
        per_domain = {k: getattr(s, k) for k in ("min_duration", "fixed_durations", "max_durations")}
        tiled = {k: tuple(v) * (len(seq) // len(v)) for k, v in per_domain.items()
                 if v is not None and 0 < len(v) < len(seq) and len(seq) % len(v) == 0}
        if tiled:
            self.settings = s = dataclasses.replace(s, **tiled)
        if len(s.min_duration) != len(seq):
            raise ValueError(f"min_duration: expected {len(seq)} values, got {s.min_duration!r}")
        if s.anchor not in r.contact_frames and s.anchor in CONTACT_ROLES and r.nc == len(CONTACT_ROLES):
            # a role name (the default "l_toe") on a robot with its own contact names
            self.settings = s = dataclasses.replace(s, anchor=r.contact_frames[CONTACT_ROLES.index(s.anchor)])
        if s.anchor not in r.contact_frames:
            raise ValueError(f"anchor: unknown contact point {s.anchor!r}")
        self.index1 = s.transcription == "index1"
        self.terms = NodeTerms(r, with_acceleration=True)
        self.t, self.nvec = self.terrain.frame()
        perm = r.relabel.contact_perm
        self.layout = L = Layout(r.nq, r.nv, r.nu, r.nc, self.nodes,
                                 impulse_points(self.seq, list(r.contact_frames), perm),
                                 power_slacks=2 if s.power == "split" else 1,
                                 between_points=len(between_points(s.power_subintervals)[0]))
        self.n = L.n
        self.schedule = compile_schedule(self.seq, r.contact_frames, r.contact_body, perm,
                                         L.domain_nodes, s.transcription, s.swing_window)
        self.modes = self.schedule.modes
        self.masks = structural_masks(r, self.terms, self.t, self.nvec)
        self.blocks = make_blocks(L, r, s, self.masks, self.terrain, (self.t, self.nvec), self.seq, self.index1)
        mid = next((b for b in self.blocks if isinstance(b, MidpointDistance)), None)
        impacts = {b.n: b for b in self.blocks if isinstance(b, Transition) and b.impact}
        between = next((b for b in self.blocks if isinstance(b, BetweenNodeDynamics)), None)
        self.evaluator = Evaluator(L, r, self.t, self.nvec, midpoints=mid, impacts=impacts,
                                   with_acceleration=self.index1, between=between)
        self.cost = CostOfTransport(L, r.weight, ImpactLoss(L, r, self.seq) if s.cost_impacts else None,
                                    sub=s.power_subintervals)
        self.simpson_factors = self.cost.c
        # variable bounds; rows: pattern and bounds of every block, stacked once
        vb = variable_bounds(L, r, self.terrain, s, self.schedule, self.seq)
        self.lb, self.ub, self.umax, self.vmax, self.d_lower = vb.lb, vb.ub, vb.umax, vb.vmax, vb.d_lower
        self.smoothing = (Smoothing(L, s.smoothing, dict(u=float(np.max(self.umax)), lam=r.weight, a=s.accel_max),
                                    s.smoothing_fields) if s.smoothing > 0 else None)
        rows = stack_rows(self.blocks, self.schedule, s)
        self.row_offsets, self.m_all = rows.offsets, rows.m_all
        self._rows_all, self._cols_all, self._cl_all, self._cu_all = rows.rows, rows.cols, rows.cl, rows.cu
        # rows with no finite bound constrain nothing: every block keeps them (same
        # rows in every domain), but IPOPT is given only the bounded ones
        self._keep, self._keep_nz = rows.keep, rows.keep[rows.rows]
        new_index = np.cumsum(self._keep) - 1
        self._rows = new_index[self._rows_all[self._keep_nz]]
        self._cols = self._cols_all[self._keep_nz]
        self.cl, self.cu = self._cl_all[self._keep], self._cu_all[self._keep]
        self.m = int(self._keep.sum())
        self.nnz = len(self._rows)
        self._E = None

    # ----------------------------------------------------------- evaluation
    def _eval(self, x, deriv: bool):
        """The evaluation data at x (:class:`EvalData`), cached for the last x."""
        x = np.asarray(x, dtype=float)
        if self._E is not None and (self._E.deriv or not deriv) and np.array_equal(x, self._E.x):
            return self._E
        self._E = self.evaluator(x, deriv)
        return self._E

    # ---------------------------------------------------- cyipopt protocol
    def energy(self, x):
        """sum_n J_n (Eq. 9): Simpson integral of the power slacks (J)."""
        return self.cost.energy(x)

    def objective(self, x):
        """Cost of transport, Eq. 11: energy / (m g d), plus the roughness penalty
        (``Settings.smoothing``) where it is on."""
        if self.smoothing is None:
            return self.cost.value(x)
        return self.cost.value(x) + self.smoothing.value(x)

    def gradient(self, x):
        if self.smoothing is None:
            return self.cost.gradient(x)
        return self.cost.gradient(x) + self.smoothing.gradient(x)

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
        """A random initial guess inside the bounds, from a recorded seed
        (:func:`amber_opt.nlp.guess.random_guess`: ``"rand"``, ``"uniform"``,
        ``"structured"``)."""
        from .guess import random_guess
        return random_guess(self, seed, kind)

    def scaling(self, kind: str = "basic"):
        """IPOPT's user scaling ``(obj, x_scaling, g_scaling)`` for the rows IPOPT sees:
        every variable and row divided by its typical size (variables:
        :func:`~amber_opt.nlp.variables.variable_scale`; rows: each block's ``scale``).
        ``kind="basic"`` is the only kind."""
        if kind != "basic":
            raise ValueError(f"scaling: expected 'basic', got {kind!r}")
        xs = 1.0 / variable_scale(self.layout, self.robot.weight)
        gs = 1.0 / np.concatenate([b.scale(self.robot.weight) for b in self.blocks])
        return 10.0, xs, gs[self._keep]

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
