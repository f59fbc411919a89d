"""Row rank of the equality Jacobian on the free columns (what IPOPT factorises),
at random points and at a converged point, per contact transcription.

    python benchmarks/rank.py [--seed 0] [--nodes 21,21,21,5]

Rows are normalised to unit length; prints the number of equality rows, the
numerical rank (singular values above 1e-10 of the largest) and the smallest
singular value. The converged point is solve_gait's default transcription.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header  # noqa: E402


def rank(nlp, x):
    r, c = nlp.jacobianstructure()
    A = sp.coo_matrix((nlp.jacobian(x), (r, c)), shape=(nlp.m, nlp.n)).toarray()
    E = A[np.ix_(nlp.cl == nlp.cu, nlp.lb < nlp.ub)]
    E /= np.linalg.norm(E, axis=1)[:, None]
    s = np.linalg.svd(E, compute_uv=False)
    return E.shape[0], int((s > 1e-10 * s[0]).sum()), s[-1]


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--nodes", default="21,21,21,5")
    a = p.parse_args(argv)
    print(header())
    from amber_opt import Flat, GaitNLP, solve_gait
    nodes = tuple(int(k) for k in a.nodes.split(","))
    for tr in ("index1", "endpoint", "literal"):
        nlp = GaitNLP(Flat(), nodes=nodes, transcription=tr)
        rows, rk, smin = rank(nlp, nlp.random_guess(a.seed, "uniform"))
        print(f"{tr:<9} random point     equality rows {rows:5d}  rank {rk:5d}  smallest sv {smin:.2e}")
    g = solve_gait(Flat(), seed=a.seed, nodes=nodes)
    nlp = GaitNLP(Flat(), nodes=nodes)
    rows, rk, smin = rank(nlp, g.x)
    print(f"{nlp.settings.transcription:<9} converged point  equality rows {rows:5d}  rank {rk:5d}  smallest sv {smin:.2e}"
          f"  ({g.status}, seed {a.seed})")


if __name__ == "__main__":
    main()
