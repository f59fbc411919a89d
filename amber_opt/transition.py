"""A step between two gaits: one step of the hybrid NLP whose ends are the two gaits' states.

A course (:mod:`amber_opt.sim.course`) walks gait A over one terrain and then gait B over the
next. The step between them has its trailing foot on A's terrain and lands on B's, so it is
neither gait's step. :func:`solve_transition` solves it as its own NLP:

* **Boundary (replacing Eq. 8).** The first node's state is A's first (the state an A step
  leaves the robot in, relative to the new stance toe); the last node's is B's last (the state
  from which B's next step starts, after the relabelling). Both are held within
  ``boundary_band`` by their variables' bounds (``Settings.boundary``); the periodic rows are
  left out, the COM travel row stays (the cost's d). Both gaits are anchored at the stance toe
  (x = 0 at the first node), so the two states are given in one frame.
* **Terrain.** The surface is A's terrain behind the stance toe and B's ahead of it
  (:func:`transition_terrain`: a :class:`~amber_opt.terrain.Course` of their straight pieces,
  smoothed by ``TRANSITION_SHARPNESS`` for the NLP), exactly the ground the course lays out
  for that step. The NLP's contact frame is the first piece's (A's): on a ramp's foot, the
  landing foot's friction cone is written in the level frame, a 0.1 rad approximation on a
  0.1 rad ramp that ``verify`` measures in the same frame and the simulator does not make.
* **Settings.** A's, with the torso pitch range and the between-node samples the wider of the
  two gaits', no speed row, and ``d_min`` at :data:`TRANSITION_D_MIN` (the hip of the step
  between a staircase and flat ground travels less than a step length).
* **Initial guess.** :func:`blend_step`, A's step turning into B's over the step.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .result import GaitResult
from .terrain import Course

#: width of the transition surface's smoothing at a kink or riser (m): a convex corner's smooth
#: surface lies s ln 2 |slope change| below the real one (0.07 mm at a 0.1 rad ramp's top), within
#: verify's penetration tolerance
TRANSITION_SHARPNESS = 0.001
#: lower bound of the COM travel of a transition step (m, ``d_min``)
TRANSITION_D_MIN = 0.05
#: ground behind and ahead of a transition step (m)
REACH = 2.0


def merge_pieces(pieces):
    """Neighbouring straight pieces ``(xa, za, xb, zb)`` on one line become one."""
    out = [list(pieces[0])]
    for xa, za, xb, zb in pieces[1:]:
        pa, pza, pb, pzb = out[-1]
        s0 = (pzb - pza) / (pb - pa)
        s1 = (zb - za) / (xb - xa)
        if abs(za - pzb) < 1e-12 and abs(s0 - s1) < 1e-12:
            out[-1][2:] = [xb, zb]
        else:
            out.append([xa, za, xb, zb])
    return [tuple(p) for p in out]


def step_advance(gait) -> tuple:
    """(dx, dz) of the hip over one step of a periodic gait, which is also where its swing toe
    lands relative to its stance toe."""
    return float(gait.q[-1, 0] - gait.q[0, 0]), float(gait.q[-1, 1] - gait.q[0, 1])


def transition_terrain(a, b, sharpness: float = TRANSITION_SHARPNESS) -> Course:
    """The ground of the step from gait ``a`` to gait ``b``: ``a``'s terrain behind the stance
    toe (x < 0), ``b``'s ahead (both in their own frames, stance toe at the origin)."""
    dx, _ = step_advance(b)
    pieces = list(a.terrain.segments(-REACH, 0.0)) + list(b.terrain.segments(0.0, dx + REACH))
    return Course(tuple(merge_pieces(pieces)), sharpness)


def transition_boundary(a, b) -> dict:
    """``Settings.boundary`` of the step from ``a`` to ``b``: ``a``'s first state, ``b``'s last."""
    return dict(start=[float(v) for v in np.r_[a.q[0], a.v[0]]], end=[float(v) for v in np.r_[b.q[-1], b.v[-1]]])


def transition_settings(a, b, **overrides) -> dict:
    """The NLP settings of the step from ``a`` to ``b`` (module docstring)."""
    sa, sb = dict(a.settings), dict(b.settings)
    out = dict(sa)
    pa, pb = sa.get("pitch_range"), sb.get("pitch_range")
    if pa is not None and pb is not None:
        out["pitch_range"] = [min(pa[0], pb[0]), max(pa[1], pb[1])]
    for k in ("midpoint_samples", "power_subintervals"):
        if sa.get(k) is not None and sb.get(k) is not None:
            out[k] = max(int(sa[k]), int(sb[k]))
    for k in ("hip_speed_min",):
        if sa.get(k) is not None and sb.get(k) is not None:
            out[k] = min(float(sa[k]), float(sb[k]))
    out.update(speed=None, speed_tol=0.0, d_min=TRANSITION_D_MIN, boundary=transition_boundary(a, b))
    out.update(overrides)
    return out


def solve_transition(a, b, ipopt_options=None, robot=None, progress=None, **overrides) -> GaitResult:
    """Solve the step from gait ``a`` to gait ``b`` (module docstring); ``overrides``: NLP
    settings over :func:`transition_settings`. Returns a GaitResult whose settings hold the
    boundary (``verify`` checks its ends against it); never raises for a solver failure."""
    from .solve import solve_gait
    for name, g in (("a", a), ("b", b)):
        if not isinstance(g, GaitResult):
            raise TypeError(f"{name}: expected a GaitResult, got {type(g).__name__}")
    if a.nodes != b.nodes:
        raise ValueError(f"b: the two gaits need one node layout, got {a.nodes} and {b.nodes}")
    if a.sequence != b.sequence:
        raise ValueError("b: the two gaits need one contact sequence")
    from .nlp import GaitNLP
    settings = transition_settings(a, b, **overrides)
    robot = robot if robot is not None else a.robot()
    terrain = transition_terrain(a, b)
    x0 = blend_guess(GaitNLP(terrain, nodes=a.nodes, robot=robot, **settings), a, b)
    g = solve_gait(terrain, nodes=a.nodes, initial_guess=x0, ipopt_options=ipopt_options, robot=robot,
                   progress=progress, **settings)
    g.stats["transition"] = dict(a=dict(terrain=repr(a.terrain), speed=float(a.speed)),
                                 b=dict(terrain=repr(b.terrain), speed=float(b.speed)), settings=settings)
    return g


def blend_guess(nlp, a, b) -> np.ndarray:
    """The NLP's vector of :func:`blend_step` (the initial guess of a transition): each gait
    re-expressed in ``nlp``'s layout (:func:`~amber_opt.nlp.guess.guess_from_gait`), then node
    by node ``w x_a + (1 - w) x_b`` with ``w`` falling from 1 to 0 over the step's time, the
    time steps, impulses and COM travel the mean of the two."""
    from .nlp.guess import guess_from_gait
    L = nlp.layout
    xa, xb = guess_from_gait(nlp, a), guess_from_gait(nlp, b)
    x = 0.5 * (xa + xb)
    D = np.array([0.5 * (xa[k] + xb[k]) * (len(nodes) - 1) / 2 for k, nodes in zip(L.dt_idx, L.domain_nodes)])
    start = np.r_[0.0, np.cumsum(D)[:-1]]
    T = float(D.sum())
    idx = L.node_off[:, None] + np.arange(L.node_size)[None, :]
    for n, nodes in enumerate(L.domain_nodes):
        t = start[n] + np.linspace(0.0, D[n], len(nodes))
        w = (1.0 - t / T)[:, None] if T > 0 else np.full((len(nodes), 1), 0.5)
        rows = idx[np.asarray(nodes)]
        x[rows] = w * xa[rows] + (1 - w) * xb[rows]
    return np.clip(x, nlp.lb, nlp.ub)


def blend_step(a, b):
    """A step that starts as gait ``a`` and ends as gait ``b``: node by node (the two must share
    their node layout), with the domain durations the mean of theirs and a weight on ``a``
    falling linearly in time from 1 at the step's start to 0 at its end. q and u are the
    weighted sums, v and a their time derivatives (the weight's rate and each gait's time scale
    included), so the reference's interpolation stays consistent. Both gaits have their stance
    toe at x = 0, so the blend starts where ``a``'s step leaves the robot relative to the new
    stance toe and ends where ``b``'s next step begins: the reference is continuous across both
    boundaries. A reference for feedback, not a solution of the dynamics."""
    if a.nodes != b.nodes or a.q.shape != b.q.shape or not np.array_equal(a.domain, b.domain):
        raise ValueError(f"transition='blend' needs gaits of one node layout, got {a.nodes} and {b.nodes}")
    dom = np.asarray(a.domain, int) - 1
    Da, Db = np.asarray(a.durations, float), np.asarray(b.durations, float)
    D = 0.5 * (Da + Db)
    start = np.r_[0.0, np.cumsum(D)[:-1]]
    T = float(D.sum())
    frac = np.zeros(len(dom))
    for n in range(len(D)):
        idx = np.nonzero(dom == n)[0]
        frac[idx] = np.linspace(0.0, 1.0, len(idx)) if len(idx) > 1 else 0.0
    t = start[dom] + frac * D[dom]
    w = (1.0 - t / T)[:, None]
    dw = -1.0 / T
    ra = np.where(D > 0, Da / np.where(D > 0, D, 1.0), 1.0)[dom][:, None]  # d tau_a / d t
    rb = np.where(D > 0, Db / np.where(D > 0, D, 1.0), 1.0)[dom][:, None]
    q = w * a.q + (1 - w) * b.q
    va, vb = a.v * ra, b.v * rb
    v = w * va + (1 - w) * vb + dw * (a.q - b.q)
    acc = w * a.a * ra ** 2 + (1 - w) * b.a * rb ** 2 + 2 * dw * (va - vb)
    u = w * a.u + (1 - w) * b.u
    f = w[..., None] * a.contact_forces + (1 - w[..., None]) * b.contact_forces
    dt = np.array([D[n] / max(int(np.sum(dom == n)) - 1, 1) for n in range(len(D))])
    return dataclasses.replace(b, t=t, q=q, v=v, a=acc, u=u, contact_forces=f, durations=D, dt=dt, step_time=T,
                               cot=float("nan"), seed=None, status="blend", success=False,
                               step_length=float(b.step_length), speed=float(b.step_length) / T)


