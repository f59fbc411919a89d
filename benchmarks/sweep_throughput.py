"""Sweep throughput: solves per minute with 1 and 2 workers, and projected study times.

    python benchmarks/sweep_throughput.py [--n 20] [--workers 1 2] [--nodes 21,21,21,5]

Runs amber_opt.sweep on flat ground (base seed 100, so the runs are not the
Table II ones) once per worker count, each into a fresh store under
results/throughput/, and prints runs per minute, the speed-up, and the
projected wall time of a 200-guess flat sweep and of the full Table II study
(7 x 200, using the mean solve time per terrain of results/table2.json where
it exists, else flat's). Targets: 200 flat guesses <= 10 min, the full study
<= 60 min, 2 workers >= 1.8x one.
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, single_thread_env  # noqa: E402

HERE = Path(__file__).resolve().parent


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=20)
    p.add_argument("--workers", type=int, nargs="*", default=[1, 2])
    p.add_argument("--nodes", default="21,21,21,5")
    p.add_argument("--seed", type=int, default=100)
    a = p.parse_args(argv)
    single_thread_env()
    import numpy as np

    from amber_opt import Flat, sweep
    print(header())
    nodes = tuple(int(k) for k in a.nodes.split(","))
    out = {}
    for w in a.workers:
        store = HERE / "results" / "throughput" / f"w{w}"
        shutil.rmtree(store, ignore_errors=True)
        t0 = time.time()
        r = sweep(Flat(), n=a.n, seed=a.seed, store=store, nodes=nodes, workers=w, progress=False)
        wall = time.time() - t0
        st = np.array([x["solve_time"] for x in r.records])
        out[w] = dict(workers=w, n=r.n, wall=wall, runs_per_min=60 * r.n / wall, converged=len(r.converged),
                      mean_solve=float(np.nanmean(st)), counts=r.counts())
        print(f"{w} worker(s): {r.n} runs in {wall:.0f} s = {60 * r.n / wall:.2f} runs/min; "
              f"{len(r.converged)}/{r.n} converged; mean solve {np.nanmean(st):.1f} s", flush=True)
    ws = sorted(out)
    if len(ws) > 1:
        sp = out[ws[-1]]["runs_per_min"] / out[ws[0]]["runs_per_min"]
        print(f"speed-up {ws[-1]} vs {ws[0]} workers: {sp:.2f}x (target >= 1.8x for 2 vs 1)")
    best = out[ws[-1]]
    flat200 = 200 / best["runs_per_min"]
    # full study: per-terrain mean solve time relative to flat, from the Table II runs
    factor = 7.0
    t2 = HERE / "results" / "table2.json"
    if t2.exists():
        rows = json.loads(t2.read_text())["rows"]
        flat_row = next((r for r in rows if r["terrain"] == "flat"), None)
        if flat_row and flat_row.get("wall"):
            factor = sum(r["wall"] for r in rows) / flat_row["wall"]
    print(f"projected with {ws[-1]} workers: 200 flat guesses {flat200:.1f} min (target <= 10); "
          f"Table II study 7 x 200 {flat200 * factor:.0f} min (terrain cost factor {factor:.2f} from "
          f"results/table2.json; target <= 60)")
    (HERE / "results" / "sweep_throughput.json").write_text(json.dumps(dict(header=header(), runs=out,
                                                                            flat200_min=flat200,
                                                                            study_min=flat200 * factor), indent=1))


if __name__ == "__main__":
    main()
