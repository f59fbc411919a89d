"""Which constraint blocks an NLP has, in row order, and their rows stacked once.

:func:`make_blocks` is the list of the paper's equations as blocks (one line per equation,
the equation in the comment); :func:`stack_rows` concatenates their sparsity patterns and
bounds. :class:`~amber_opt.nlp.problem.GaitNLP` calls both once, at construction.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..hermite_simpson import between_points
from .blocks import (Anchor, BetweenNodeCone, BetweenNodeDynamics, BetweenNodePower, BetweenNodeTorque,
                     Collocation, ContactAcceleration, ContactDistance, ContactSlip, ContactVelocity, Dynamics,
                     FrictionCone, MidpointDistance, PassiveJoint, PowerSlack, PowerSplit, SoleClearance, Speed,
                     Transition, VelocityDefect)
from .settings import passive_joints
from .variables import torque_bound

#: fractions of every node interval where the torque bound and the friction cone are held
#: between the nodes (with ``power_subintervals`` > 2): k / 8 but the midpoint. The
#: quadratics of u and of the forces can overshoot between samples by their curvature
#: times the squared spacing over 8; at quarters alone the forces left the cone by up to
#: 9 N between them on (15, 15, 15, 5) nodes, against verify's 1 % of the weight.
LIMIT_FRACTIONS = (0.125, 0.25, 0.375, 0.625, 0.75, 0.875)


def _fractions(k):
    """k evenly spaced interior points of [0, 1]."""
    return tuple((i + 1) / (k + 1) for i in range(k))


def make_blocks(L, robot, s, masks, terrain, frame, seq, index1: bool) -> list:
    """The constraint blocks in row order (Sec. III-IV of the paper).

    ``L`` the layout, ``s`` the resolved settings, ``masks`` the structural masks of the
    model terms, ``frame`` the surface's (tangent, normal), ``seq`` the contact sequence
    with its node counts, ``index1`` whether the index-1 contact transcription is used."""
    r, mk, ter = robot, masks, terrain
    t, nvec = frame
    between = between_points(s.power_subintervals)[0]
    passive = [i for i, *_ in passive_joints(r, s.passive)]                      # out of the cost
    blocks = [Collocation(L)]                                                    # Eq. 3
    if s.velocity_defect_max is not None:                                        # Eq. 3 between nodes
        blocks.append(VelocityDefect(L, s.velocity_defect_max))
    blocks += [Dynamics(L, mk),                                                  # Eq. 4
               FrictionCone(L, s.mu),                                            # Eqs. 13-15
               ContactDistance(L, mk, ter),                                      # Eqs. 13-16
               ContactVelocity(L, mk, t, nvec),                                  # Eqs. 13-15
               PowerSplit(L, r.actuated, passive) if s.power == "split"
               else PowerSlack(L, r.actuated, passive)]                          # Eq. 9
    if L.between_points:                                                         # Eqs. 9-11 between nodes
        blocks += [BetweenNodePower(L, r.actuated, between, passive),
                   BetweenNodeTorque(L, torque_bound(r, s), LIMIT_FRACTIONS),    # bounds between nodes
                   BetweenNodeCone(L, s.mu, LIMIT_FRACTIONS)]
    if s.dynamics_between_nodes is not None:                                     # Eq. 4 between nodes
        blocks.append(BetweenNodeDynamics(L, mk, between, s.dynamics_between_nodes))
    if index1:                                                                   # Eq. 4, contact rows
        blocks.append(ContactAcceleration(L, mk, t, nvec))
    if s.slip_band is not None:                                                  # Eqs. 13-15, in position
        blocks.append(ContactSlip(L, mk, t))
    mid = None
    if s.midpoint_clearance:                                                     # Eq. 16 between nodes
        mid = MidpointDistance(L, mk, ter, fractions=_fractions(s.samples_between_nodes(ter)))
        blocks.append(mid)
    if not ter.planar and s.sole_points > 0:                                     # Eq. 16 along soles
        blocks.append(SoleClearance(L, mk, ter, r.feet, fractions=_fractions(s.sole_points), mid=mid))
    for n in range(len(seq)):                                                    # Eqs. 7-8
        periodic = n == len(seq) - 1                                             # Eq. 8 closes the period
        perm = r.relabel.q_perm if seq.transitions[n].relabel else np.arange(r.nq)
        blocks.append(Transition(L, n, seq.next_domain(n), perm, L.impulse_points[n], mk, ter, t, nvec, periodic,
                                 open_end=periodic and s.boundary is not None))
    blocks.append(Anchor(L, r.contact_frames.index(s.anchor), mk))               # the origin
    if s.speed is not None:                                                      # speed as a parameter
        blocks.append(Speed(L, s.speed, s.speed_tol))
    if s.passive:                                                                # a prosthesis's law
        blocks.append(PassiveJoint(L, r.actuated, passive_joints(r, s.passive)))
    return blocks


@dataclass
class Rows:
    """Every block's rows stacked: the COO pattern (``rows``, ``cols``), the bounds (``cl``,
    ``cu``), each block's row range by name (``offsets``), the row count ``m_all`` and which
    rows have a finite bound (``keep``: the ones IPOPT sees)."""
    rows: np.ndarray
    cols: np.ndarray
    cl: np.ndarray
    cu: np.ndarray
    offsets: dict
    m_all: int
    keep: np.ndarray


def stack_rows(blocks, schedule, settings) -> Rows:
    rows, cols, cl, cu, offsets, off = [], [], [], [], {}, 0
    for blk in blocks:
        jr, jc = blk.pattern()
        rows.append(np.asarray(jr) + off); cols.append(np.asarray(jc))
        lo, hi = blk.bounds(schedule, settings)
        cl.append(lo); cu.append(hi)
        offsets[blk.name] = (off, off + blk.rows)
        off += blk.rows
    cl, cu = np.concatenate(cl), np.concatenate(cu)
    return Rows(np.concatenate(rows).astype(np.int64), np.concatenate(cols).astype(np.int64), cl, cu, offsets,
                off, np.isfinite(cl) | np.isfinite(cu))
