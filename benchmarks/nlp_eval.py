"""Median times of objective, gradient, constraints and Jacobian at paper nodes, at fresh points.

    python benchmarks/nlp_eval.py [--transcription index1] [--reps 30] [--processes 2]

Every call gets an x not seen before (the NLP keeps the model terms of the
last x, so a repeated x would time the cache). ``--processes 2`` runs two
copies at once, one per core, as a sweep's two solves share the machine;
each copy prints its own figures. Model terms (``nlp.evaluator``) are timed
apart from the assembly of the blocks.
"""
from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, single_thread_env  # noqa: E402


def measure(transcription: str, reps: int) -> str:
    single_thread_env()
    from amber_opt import Flat, GaitNLP
    nlp = GaitNLP(Flat(), nodes=(21, 21, 21, 5), transcription=transcription)
    seeds = iter(range(10 ** 6))

    def med(fun):
        out = []
        for _ in range(reps):
            x = nlp.random_guess(next(seeds), "uniform")      # fresh: never evaluated before
            t = time.perf_counter(); fun(x); out.append(time.perf_counter() - t)
        out = np.array(out) * 1e3
        return f"{np.median(out):7.2f} ms ({out.min():.2f}-{out.max():.2f}, 90% {np.percentile(out, 90):.2f})"

    lines = [f"transcription {transcription}: n = {nlp.n}, m = {nlp.m}, nnz = {nlp.nnz}",
             f"objective         {med(nlp.objective)}",
             f"gradient          {med(nlp.gradient)}",
             f"constraints       {med(nlp.constraints)}",
             f"jacobian          {med(nlp.jacobian)}",
             f"  model terms     {med(lambda x: nlp.evaluator(x, True))}",
             f"  values only     {med(lambda x: nlp.evaluator(x, False))}"]
    E = nlp.evaluator(nlp.random_guess(10 ** 7, "uniform"), True)
    out = {}
    for b in nlp.blocks:
        ts = []
        for _ in range(reps):
            t = time.perf_counter(); b.jac(E); ts.append(time.perf_counter() - t)
        out[b.name] = np.median(ts) * 1e3
    lines.append("  assembly        " + f"{sum(out.values()):7.2f} ms  "
                 + ", ".join(f"{k} {v:.2f}" for k, v in out.items() if v > 0.02))
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--transcription", default="index1")
    p.add_argument("--reps", type=int, default=30)
    p.add_argument("--processes", type=int, default=1, help="copies run at once (2: both cores busy)")
    a = p.parse_args(argv)
    print(header())
    if a.processes == 1:
        print(measure(a.transcription, a.reps))
        return
    with ProcessPoolExecutor(a.processes) as ex:
        futs = [ex.submit(measure, a.transcription, a.reps) for _ in range(a.processes)]
        for i, f in enumerate(futs):
            print(f"--- process {i + 1} of {a.processes} (running at once)")
            print(f.result())


if __name__ == "__main__":
    main()
