"""The paper's Table II beside ours: seven terrains, each from N seeded random guesses.

    python benchmarks/table2.py --seeds 10 [--workers 2] [--nodes 21,21,21,5] [--terrains flat ramp:-0.1 ...]
        [--store benchmarks/results/table2] [--set key=value ...]

Each terrain is a resumable sweep (amber_opt.sweep, base seed 0, run i from
guess seed run_seed(0, i)) stored under --store/<terrain>; an interrupted run
resumes where it stopped. Prints, per terrain, the best COT, step time (sum
of the domain durations), speed, dt per domain and the converged / verified
counts, then the paper's trends checked on our figures. Writes
results/table2.json and the Fig. 6 histograms, results/fig6_table2.png.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, parse_kv, single_thread_env  # noqa: E402

HERE = Path(__file__).resolve().parent


def main(argv=None):
    from amber_opt.study import PAPER, format_table2, table2
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=10, help="runs per terrain (the paper: 200)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--nodes", default="21,21,21,5")
    p.add_argument("--terrains", nargs="*", default=list(PAPER))
    p.add_argument("--store", default=str(HERE / "results" / "table2"))
    p.add_argument("--set", nargs="*", default=[], help="NLP settings key=value (all terrains)")
    p.add_argument("--no-progress", action="store_true")
    a = p.parse_args(argv)
    single_thread_env()
    print(header())
    nodes = tuple(int(k) for k in a.nodes.split(","))
    settings = parse_kv(a.set)
    print(f"seeds per terrain: {a.seeds} (sweep base seed 0)  nodes: {nodes}  settings: {settings or 'defaults'}")
    res = table2(seeds=a.seeds, store=a.store, terrains=a.terrains, nodes=nodes, workers=a.workers,
                 progress=not a.no_progress, log=lambda s: print(s, flush=True), **settings)
    print()
    print(format_table2(res))
    out = HERE / "results" / "table2.json"
    sweeps = res.pop("sweeps")
    out.write_text(json.dumps(dict(header=header(), **res), indent=1))
    print(f"\nwrote {out}")
    from amber_opt import plots
    png = HERE / "results" / "fig6_table2.png"
    plots.cot_histogram(sweeps, out=png, paper_best={k: v[0] for k, v in PAPER.items()})
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
