"""Median times of objective, gradient, constraints and Jacobian at paper nodes.

    python benchmarks/nlp_eval.py [--transcription index1] [--reps 30]

Each call gets a fresh x (the NLP caches model terms per x). Model terms are
timed separately from the assembly of the blocks.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--transcription", default="index1")
    p.add_argument("--reps", type=int, default=30)
    a = p.parse_args(argv)
    print(header())
    from amber_opt import Flat, GaitNLP
    nlp = GaitNLP(Flat(), nodes=(21, 21, 21, 5), transcription=a.transcription)
    xs = [nlp.random_guess(s, "uniform") for s in range(a.reps)]

    def med(fun):
        out = []
        for x in xs:
            nlp._E = None
            t = time.perf_counter(); fun(x); out.append(time.perf_counter() - t)
        out = np.array(out) * 1e3
        return f"{np.median(out):7.2f} ms ({out.min():.2f}-{out.max():.2f})"

    print(f"transcription {a.transcription}: n = {nlp.n}, m = {nlp.m}, nnz = {nlp.nnz}")
    print("objective        ", med(nlp.objective))
    print("gradient         ", med(nlp.gradient))
    print("constraints      ", med(nlp.constraints))
    print("jacobian         ", med(nlp.jacobian))
    print("  model terms    ", med(lambda x: nlp._eval(x, True)))
    E = nlp._eval(xs[0], True)
    out = {}
    for b in nlp.blocks:
        ts = []
        for _ in range(a.reps):
            t = time.perf_counter(); b.jac(E); ts.append(time.perf_counter() - t)
        out[b.name] = np.median(ts) * 1e3
    print("  assembly       ", f"{sum(out.values()):7.2f} ms  " + ", ".join(f"{k} {v:.2f}" for k, v in out.items() if v > 0.02))


if __name__ == "__main__":
    main()
