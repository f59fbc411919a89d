"""Between-node refinement: check a solved gait's between-node rows densely,
and say how the NLP must be refined where they fail.

Eq. 16 (``Phi >= 0``) and the contact rows of Eqs. 13-15 hold on the whole
trajectory, but the NLP imposes them at nodes and at a few samples between
adjacent nodes (:class:`~amber_opt.nlp.blocks.clearance.MidpointDistance`). A
converged gait can dip between those samples: a swing heel crossing a stair
edge, a swing toe skimming a long interval, a stance point at the edge of its
band at two nodes. This is the constraint-point side of mesh refinement in
direct collocation: after a solve, the same rows are evaluated at
``REFINE_SAMPLES`` (31) fractions of every interval; where one fails by more than
``refine_tol``, the NLP is rebuilt with more samples (``2 s + 1``: the old
fractions are kept) or, for a stance point, with its drift band between nodes
(``band_between_nodes``), and solved again from the gait
(:func:`amber_opt.solve.solve_gait` does the rounds; ``Settings.refine``).

What the dense check requires (its rows are the NLP's own, built with
``band_between_nodes`` so that stance points are bounded from above too):

* a point in contact at neither node of an interval:
  ``Phi >= clearance_margin - band_position`` (-0.1 mm by default), and a sole
  point of a swinging foot likewise: between samples a swinging point may
  graze the surface as deep as the contact band lets a stance point sit (the
  NLP holds it to ``>= clearance_margin`` at the samples);
* a point in contact at one node: ``Phi >= -band_position``;
* a point in contact at both: ``|Phi| <= band_position`` (the drift band).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

#: fractions k / 32 of every node interval: denser than any sampling the NLP uses
REFINE_SAMPLES = 31


@dataclass
class BetweenNodeCheck:
    """Worst violations of the between-node rows at ``samples`` fractions (m).

    ``clearance``: how far a point that must clear the terrain (free at
    neither or one node of its interval, or a sole point) is below what the
    check requires of it (module docstring); ``drift``: how far a point in contact at both nodes is outside its
    band. ``where`` names the worst row of each. ``samples``: the NLP's own
    samples per interval, the ones the gait was solved with."""
    clearance: float
    drift: float
    samples: int
    dense: int
    where: dict = field(default_factory=dict)

    def needs(self, tol: float) -> dict:
        """Settings that refine the NLP where a check fails by more than ``tol``
        (empty when none does)."""
        out = {}
        if self.clearance > tol:
            out.update(midpoint_clearance=True, midpoint_samples=2 * self.samples + 1)
        if self.drift > tol:
            out["band_between_nodes"] = True
        return out

    def as_dict(self) -> dict:
        return dict(clearance=self.clearance, drift=self.drift, samples=self.samples, dense=self.dense,
                    where=dict(self.where))


def between_node_check(nlp, x, dense: int = REFINE_SAMPLES) -> BetweenNodeCheck:
    """Evaluate ``nlp``'s between-node rows at ``dense`` fractions of every
    node interval at ``x`` (a solution of ``nlp``)."""
    from .problem import GaitNLP
    from .blocks.clearance import MidpointDistance, SoleClearance
    if isinstance(dense, bool) or not isinstance(dense, int) or dense < 1:
        raise ValueError(f"dense: expected an integer >= 1, got {dense!r}")
    s = nlp.settings
    kw = dict(asdict(s), midpoint_samples=dense, band_between_nodes=True, midpoint_clearance=True)
    chk = GaitNLP(nlp.terrain, nodes=nlp.nodes, robot=nlp.robot, sequence=nlp.seq, **kw)
    g = chk.constraints_all(np.asarray(x, float))
    cl, cu = chk.bounds_all()
    worst = {"clearance": (0.0, ""), "drift": (0.0, "")}
    frames = nlp.robot.contact_frames
    for blk in chk.blocks:
        if not isinstance(blk, (MidpointDistance, SoleClearance)):
            continue
        a, b = chk.row_offsets[blk.name]
        lo, hi, val = cl[a:b], cu[a:b], g[a:b]
        # a swinging point (bound clearance_margin >= 0) may graze between samples as
        # deep as a stance point may sit: band_position below its bound
        lo = np.where(np.isfinite(lo) & (lo >= 0), lo - s.band_position, lo)
        below = np.where(np.isfinite(lo), lo - val, 0.0)
        above = np.where(np.isfinite(hi), val - hi, 0.0)
        if isinstance(blk, MidpointDistance):
            both = np.isfinite(hi)               # stance: bounded on both sides
            kinds = (("drift", np.maximum(below, above) * both), ("clearance", below * ~both))
        else:
            kinds = (("clearance", below),)
        for kind, v in kinds:
            i = int(np.argmax(v)) if v.size else 0
            if v.size and v[i] > worst[kind][0]:
                worst[kind] = (float(v[i]), _where(blk, i, chk, frames))
    return BetweenNodeCheck(clearance=worst["clearance"][0], drift=worst["drift"][0],
                            samples=s.samples_between_nodes(nlp.terrain), dense=dense,
                            where={k: w for k, (v, w) in worst.items() if v > 0})


def _where(blk, i, chk, frames) -> str:
    """A row of a between-node block, in words: point, domain, node, fraction."""
    from .blocks.clearance import MidpointDistance
    L = chk.layout
    if isinstance(blk, MidpointDistance):
        sample, c = divmod(i, L.nc)
        name = frames[c]
    else:
        if i < blk.node_rows:
            return f"sole row {i} at a node"
        sample, r = divmod(i - blk.node_rows, blk.per_node)
        f, bi = divmod(r, len(blk.b))
        name = f"{frames[blk.feet[f][0]]}-{frames[blk.feet[f][1]]} sole at {blk.b[bi]:.2f}"
        blk = blk.mid
    k0 = int(blk.pairs[sample, 0])
    dom = next(n for n, nodes in enumerate(L.domain_nodes) if k0 in nodes)
    return f"{name} in D{dom + 1} after node {k0 - L.domain_nodes[dom][0]} (s = {blk.s[sample]:.3f})"
