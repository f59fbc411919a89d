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


def simpson_factors(nodes) -> np.ndarray:
    """Simpson weight factors c_k of Eq. 10 at every node of every domain
    (``w_k = c_k dt_n``): 1/6 at the ends, 2/3 at interval midpoints, 1/3 at
    shared interval ends. ``nodes``: node count per domain (odd)."""
    out = []
    for M in nodes:
        c = np.where(np.arange(M) % 2 == 1, 2.0 / 3.0, 1.0 / 3.0)
        c[0] = c[-1] = 1.0 / 6.0
        out.append(c)
    return np.concatenate(out)


def mechanical_energy(u, v_act, dt, nodes) -> float:
    """Eq. 9-10: Simpson integral of sum_i |u_i v_i| (J). ``u, v_act (N, nu)``
    at every node, ``dt`` per domain, ``nodes`` per domain."""
    P = np.abs(np.asarray(u) * np.asarray(v_act)).sum(axis=1)
    dt_node = np.repeat(np.asarray(dt, float), nodes)
    return float(np.sum(simpson_factors(nodes) * dt_node * P))


def cost_of_transport(u, v_act, dt, nodes, weight, d) -> float:
    """Eq. 11: mechanical energy over (m g d)."""
    return mechanical_energy(u, v_act, dt, nodes) / (weight * d)
