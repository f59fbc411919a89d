"""The contact schedule: per node and per contact point, its mode and which of
its equality rows are imposed. A pure function of (contact sequence, robot's
contact points, nodes, transcription), compiled once per problem; every bound
that depends on a contact mode (Eqs. 13-15) is read from it.

Modes by bounds (Eqs. 13-15). Every node of every domain has the same
variables and the same rows; a contact point's mode only sets bounds:

=========  ==================  ===========  ===================  ============
mode       lam_n, lam_x-/+     Phi row      gamma (t, n)         cone row
=========  ==================  ===========  ===================  ============
active     >= 0                = 0          = 0                  >= 0
inactive   = 0                 >= 0         free                 free
guard      = 0                 = 0          t free, n <= 0       free
=========  ==================  ===========  ===================  ============

Transcriptions: which of an active point's equality rows are imposed
(``imposed[g, c] = (Phi, gamma_t, gamma_n)``). An equality row that other rows
imply exactly makes the equality Jacobian rank-deficient at feasible points,
and IPOPT then spends its iterations on inertia correction.

``"index1"`` (the default): velocity imposed only at the first node after a
strike, position never (guards impose it; drift bands elsewhere, see the
contact blocks), acceleration rows at every active node.

``"endpoint"``:

* at interval midpoints (odd local node index) Phi and the normal gamma are
  left free: along a Hermite-Simpson interval the cubic q(t) is fixed by
  (q, v) at its two ends, so a contact coordinate that is linear in q (a flat
  foot's sole angle) is zero at the midpoint, with zero rate, exactly when it
  is zero with zero rate at both ends. The tangential gamma stays imposed
  at every node: there is no tangential position row, and with the tangential
  velocity zero at the two ends only, the point could slide between them
  (measured: 1.3 m of sliding in a converged gait before this rule);
* at the first node of a domain, Phi is free if the point was in contact at
  the previous domain's last node (q is continuous), and gamma too if the
  transition has no impact (v is continuous).

``"literal"``: Phi = 0 and gamma = 0 at every node of every active point, as
Eq. 13 reads.

For ``"endpoint"`` and ``"index1"``, on a body with two active points whose
velocity rows are both imposed (a flat foot), the second point's tangential
gamma is free: the tangential velocities of heel and toe are equal when the
sole lies on the surface, so that row is implied; the second point then takes
no tangential impulse (``free_t_first``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..hybrid import ACTIVE, GUARD, INACTIVE, ContactSequence


@dataclass(frozen=True)
class ContactSchedule:
    """Compiled contact modes of one problem. N nodes, nc contact points.

    Attributes
    ----------
    modes : (N, nc) array of str
        ``"active"``, ``"inactive"`` or ``"guard"`` at every node.
    imposed : (N, nc, 3) bool
        Equality rows imposed: Phi, gamma_t, gamma_n.
    flat_second : (N, nc) bool
        Active and the second active point of its body (a flat foot): its
        tangential acceleration row is implied by the first's.
    free_t_first : frozenset of (domain, c)
        Points whose tangential gamma is freed at the first node of a domain
        (flat foot after a strike): their tangential impulse is 0.
    impulse_points : tuple of tuple of int
        Per transition: contact indices taking an impulse, labelled as before it.
    transcription : str
    swing_mid : (N, nc) bool
        The ``swing_window`` (by nodes; the middle third by default) of every run of nodes in
        which the point's foot has no active point: where ``swing_clearance`` applies.
    """

    modes: np.ndarray
    imposed: np.ndarray
    flat_second: np.ndarray
    free_t_first: frozenset
    impulse_points: tuple
    transcription: str
    swing_mid: np.ndarray

    @property
    def active(self) -> np.ndarray:
        """(N, nc) bool."""
        return self.modes == ACTIVE

    def active_at_either(self, pairs: np.ndarray) -> np.ndarray:
        """(P, nc) bool: active at either node of each pair (P, 2) of nodes."""
        A = self.active
        return A[pairs[:, 0]] | A[pairs[:, 1]]


def impulse_points(seq: ContactSequence, contact_frames, contact_perm) -> tuple:
    """Per transition: contact indices that take an impulse (points in contact
    right after a strike), in the labelling of the pre-impact state."""
    out = []
    for n, tr in enumerate(seq.transitions):
        if not tr.impact:
            out.append(()); continue
        idx = [contact_frames.index(p) for p in seq.domains[seq.next_domain(n)].active]
        if tr.relabel:  # the next domain is labelled after the swap
            idx = [int(contact_perm[i]) for i in idx]
        out.append(tuple(sorted(idx)))
    return tuple(out)


def compile_schedule(seq: ContactSequence, contact_frames, contact_body, contact_perm,
                     domain_nodes, transcription: str, swing_window=(1 / 3, 2 / 3)) -> ContactSchedule:
    """Modes and imposed rows of every (node, point).

    Parameters
    ----------
    seq : ContactSequence
    contact_frames : sequence of str
        The robot's contact points, in its order.
    contact_body : sequence
        The body of each contact point (two points on one body: a foot).
    contact_perm : (nc,) int
        Where the relabelling of Eq. 8 sends each contact point.
    domain_nodes : list of (M_n,) int arrays
        Global node indices of each domain (``Layout.domain_nodes``).
    transcription : {"index1", "endpoint", "literal"}
    swing_window : (float, float)
        Shares of each swing where ``swing_mid`` is set (``Settings.swing_window``).
    """
    nc = len(contact_frames)
    N = sum(len(d) for d in domain_nodes)
    modes = np.empty((N, nc), dtype=object)
    imposed = np.zeros((N, nc, 3), bool)
    flat_second = np.zeros((N, nc), bool)
    free_t_first = set()
    nd = len(seq)
    for n, nodes in enumerate(domain_nodes):
        M = len(nodes)
        prev = (n - 1) % nd
        prev_tr = seq.transitions[prev]
        for k, g in enumerate(nodes):
            for c, name in enumerate(contact_frames):
                mode = modes[g, c] = seq.mode(n, name, last_node=(k == M - 1))
                if mode == GUARD:
                    imposed[g, c, 0] = True
                if mode != ACTIVE:
                    continue
                imp_phi = imp_t = imp_n = True
                if transcription == "index1":
                    imp_phi = False
                    imp_t = imp_n = k == 0 and prev_tr.impact
                elif transcription == "endpoint":
                    if k % 2 == 1:
                        imp_phi = imp_n = False
                    if k == 0:
                        cp = int(contact_perm[c]) if prev_tr.relabel else c
                        if seq.mode(prev, contact_frames[cp], last_node=True) in (ACTIVE, GUARD):
                            imp_phi = False
                            if not prev_tr.impact:
                                imp_t = imp_n = False
                imposed[g, c] = (imp_phi, imp_t, imp_n)
            if transcription in ("endpoint", "index1"):  # flat foot: one tangential row of two
                for c2 in range(nc):
                    for c1 in range(c2):
                        if contact_body[c1] == contact_body[c2] and imposed[g, c1, 1] and imposed[g, c2, 1]:
                            imposed[g, c2, 1] = False
                            if k == 0:
                                free_t_first.add((n, c2))
            for c in range(nc):
                flat_second[g, c] = modes[g, c] == ACTIVE and any(
                    contact_body[c1] == contact_body[c] and modes[g, c1] == ACTIVE for c1 in range(c))
    return ContactSchedule(modes=modes, imposed=imposed, flat_second=flat_second,
                           free_t_first=frozenset(free_t_first),
                           impulse_points=impulse_points(seq, list(contact_frames), contact_perm),
                           transcription=transcription, swing_mid=swing_middle(modes, contact_body, swing_window))


def swing_middle(modes: np.ndarray, contact_body, window=(1 / 3, 2 / 3)) -> np.ndarray:
    """(N, nc) bool: the ``window`` (shares of its nodes; the middle third by default) of each run of
    nodes where a foot has no active point."""
    a, b = (float(w) for w in window)
    N, nc = modes.shape
    out = np.zeros((N, nc), bool)
    for body in dict.fromkeys(contact_body):
        pts = [c for c in range(nc) if contact_body[c] == body]
        free = ~np.any(modes[:, pts] == ACTIVE, axis=1)
        k = 0
        while k < N:
            if not free[k]:
                k += 1
                continue
            end = k
            while end < N and free[end]:
                end += 1
            n = end - k
            lo, hi = k + int(np.floor(n * a + 1e-9)), end - int(np.floor(n * (1 - b) + 1e-9))
            out[lo:hi, pts] = modes[lo:hi, pts] == INACTIVE
            k = end
    return out


__all__ = ["ContactSchedule", "compile_schedule", "impulse_points", "ACTIVE", "INACTIVE", "GUARD"]
