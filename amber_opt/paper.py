"""The paper's published figures (Chao & Hur), as data: what our results are compared with.

A leaf module: it imports nothing of the package, so anything may read it.
"""
from __future__ import annotations

#: Table II: terrain name (as ``amber_opt.terrain.parse_terrain`` reads it) ->
#: (COT, step time in s, dt per domain in s)
TABLE_II = {
    "flat": (0.096, 1.35, [0.030, 0.030, 0.014, 1e-5]),
    "ramp:-0.1": (0.121, 1.48, [0.030, 0.030, 0.021, 1e-5]),
    "ramp:-0.2": (0.214, 1.59, [0.030, 0.030, 0.023, 0.023]),
    "ramp:0.1": (0.170, 1.39, [0.030, 0.030, 0.016, 1e-5]),
    "ramp:0.2": (0.266, 1.58, [0.030, 0.030, 0.022, 0.028]),
    "stairs:-0.1,0.5": (0.356, 1.20, [0.030, 0.030, 0.006, 1e-5]),
    "stairs:0.08,0.5": (0.357, 1.16, [0.030, 0.030, 0.004, 1e-5]),
}

#: Table I: the size of the paper's NLP (AMBER 3, nodes (21, 21, 21, 5))
TABLE_I = dict(free_variables=2355, constraints=2721, equality=1927, inequality=794, domains=4,
               nodes=[21, 21, 21, 5], density="0.4%")

#: the torque bound seen in the authors' controller configuration (N m)
TORQUE_BOUND = 71.5
