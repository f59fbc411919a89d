"""The maths of Hermite-Simpson collocation, once: the cubic Hermite between
two nodes (what the collocation of Eq. 3 implies between them), Simpson's
weights (Eq. 10) and the cost of transport from trajectories (Eq. 11).

Used by the NLP's between-node rows, ``verify``, ``export`` and ``sim``.
"""
from __future__ import annotations

import numpy as np


def hermite_weights(s):
    """Cubic Hermite basis at fractions s: the weights of q0, h v0, q1, h v1."""
    s = np.asarray(s, float)
    return (2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2)


def hermite_rate_weights(s):
    """Derivative of the basis with respect to s: weights of q0, h v0, q1, h v1
    in ``h dq/dt``."""
    s = np.asarray(s, float)
    return (6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s)


def hermite(q0, v0, q1, v1, h, s):
    """The cubic Hermite of q on [0, h] at fractions s (S,): (S, nq)."""
    w = [wi[:, None] for wi in hermite_weights(np.atleast_1d(s))]
    return w[0] * q0 + w[1] * h * v0 + w[2] * q1 + w[3] * h * v1


def hermite_rate(q0, v0, q1, v1, h, s):
    """dq/dt of :func:`hermite` at fractions s (S,): (S, nq)."""
    w = [wi[:, None] for wi in hermite_rate_weights(np.atleast_1d(s))]
    return (w[0] * q0 + w[2] * q1) / h + w[1] * v0 + w[3] * v1


def quadratic_weights(s):
    """Lagrange basis of the quadratic through fractions 0, 1/2, 1 at fractions s:
    the weights of the values at k-1, k, k+1 (how u and the forces run between nodes)."""
    s = np.asarray(s, float)
    return 2 * (s - 0.5) * (s - 1), -4 * s * (s - 1), 2 * s * (s - 0.5)


def composite_simpson(sub: int) -> tuple:
    """Composite Simpson's rule on ``sub`` (even, >= 2) equal sub-intervals of
    [0, 1]: fractions (sub + 1,) and weights (sub + 1,) summing to 1."""
    if isinstance(sub, bool) or not isinstance(sub, (int, np.integer)) or sub < 2 or sub % 2:
        raise ValueError(f"power_subintervals: expected an even number >= 2, got {sub!r}")
    w = np.ones(sub + 1)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    return np.linspace(0.0, 1.0, sub + 1), w / (3.0 * sub)


def between_points(sub: int) -> tuple:
    """The quadrature points of the rule :func:`composite_simpson` that are not
    nodes (fractions other than 0, 1/2, 1), and their weights: ((E,), (E,))."""
    f, w = composite_simpson(sub)
    keep = np.ones(sub + 1, bool)
    keep[[0, sub // 2, sub]] = False
    return f[keep], w[keep]


def simpson_factors(nodes, sub: int = 2) -> np.ndarray:
    """Weight factors c_k of the nodes in the cost's quadrature (``w_k = c_k dt_n``):
    composite Simpson on ``sub`` sub-intervals of every node interval. ``sub=2``
    is Eq. 10, Simpson's rule on the nodes: 1/6 at the ends, 2/3 at interval
    midpoints, 1/3 at shared interval ends. ``nodes``: node count per domain (odd)."""
    _, w = composite_simpson(sub)
    out = []
    for M in nodes:
        c = np.zeros(M)
        c[0:-1:2] += w[0]
        c[2::2] += w[-1]
        c[1::2] += w[sub // 2]
        out.append(c)
    return np.concatenate(out)


def between_node_power(u, v_act, a_act, dt, nodes, sub: int) -> np.ndarray:
    """``u_i v_i`` at the between-node points of the quadrature (:func:`between_points`)
    of every interval: (I, E, nu). u runs on the quadratic through each
    interval's three nodes, v on the cubic Hermite through (v, a) at its knots."""
    f, _ = between_points(sub)
    u, v_act, a_act = (np.asarray(z, float) for z in (u, v_act, a_act))
    if len(f) == 0:
        return np.zeros((0, 0, u.shape[1]))
    wu = [wi[:, None] for wi in quadratic_weights(f)]
    out, start = [], 0
    for n, M in enumerate(nodes):
        h = float(np.asarray(dt, float)[n])
        for k in range(start, start + M - 1, 2):
            U = wu[0] * u[k] + wu[1] * u[k + 1] + wu[2] * u[k + 2]
            V = hermite(v_act[k], a_act[k], v_act[k + 2], a_act[k + 2], h, f)
            out.append(U * V)
        start += M
    return np.array(out)


def power_integrals(u, v_act, dt, nodes, a_act=None, sub: int = 2) -> dict:
    """Integrals (J) of the actuator power by the cost's quadrature (composite
    Simpson on ``sub`` sub-intervals per node interval; ``sub=2``: the nodes
    only, Eq. 10; more needs ``a_act``): ``abs`` of sum_i |u_i v_i| (Eq. 9),
    ``positive`` of sum_i max(u_i v_i, 0), ``negative`` of sum_i max(-u_i v_i, 0).
    ``u, v_act, a_act (N, nu)`` at every node, ``dt`` per domain, ``nodes`` per domain."""
    P = np.asarray(u, float) * np.asarray(v_act, float)
    dt = np.asarray(dt, float)
    w = simpson_factors(nodes, sub) * np.repeat(dt, nodes)
    out = dict(abs=float(w @ np.abs(P).sum(axis=1)), positive=float(w @ np.maximum(P, 0).sum(axis=1)),
               negative=float(w @ np.maximum(-P, 0).sum(axis=1)))
    if sub > 2:
        _, wb = between_points(sub)
        Pb = between_node_power(u, v_act, a_act, dt, nodes, sub)                      # (I, E, nu)
        W = np.repeat(dt, [(M - 1) // 2 for M in nodes])[:, None] * wb[None, :]       # (I, E)
        out["abs"] += float(np.sum(W * np.abs(Pb).sum(axis=2)))
        out["positive"] += float(np.sum(W * np.maximum(Pb, 0).sum(axis=2)))
        out["negative"] += float(np.sum(W * np.maximum(-Pb, 0).sum(axis=2)))
    return out


def mechanical_energy(u, v_act, dt, nodes, a_act=None, sub: int = 2) -> float:
    """Eqs. 9-10: the integral of sum_i |u_i v_i| (J) by the cost's quadrature
    (:func:`power_integrals`)."""
    return power_integrals(u, v_act, dt, nodes, a_act, sub)["abs"]


def cost_of_transport(u, v_act, dt, nodes, weight, d, a_act=None, sub: int = 2) -> float:
    """Eq. 11: mechanical energy over (m g d)."""
    return mechanical_energy(u, v_act, dt, nodes, a_act, sub) / (weight * d)
