"""A gait library built over a grid, and what continuation buys against random restarts.

    python benchmarks/library_build.py --terrains ramp:-0.1 ramp:-0.05 flat ramp:0.05 ramp:0.1 \\
        --speeds 0.6 0.7 0.8 0.9 1.0 1.1 1.2 --store benchmarks/results/library/ramps [--random] [--workers 2]

Builds (or resumes) the library with :func:`amber_opt.library.build_library` and prints, per cell,
how it was solved (continuation or random seed), its iterations and solve time over all its
attempts, whether it verifies and walks 20 steps in MuJoCo, and its COT of the motion; then the
totals: cells usable and walking, iterations per cell (median, mean), the build's wall time.
``--random`` solves every cell from ``--restarts`` random guesses alone (the baseline). Solve
times are of two solves sharing the two cores.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, parse_kv  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--terrains", nargs="+", required=True)
    p.add_argument("--speeds", nargs="+", type=float, required=True)
    p.add_argument("--store", required=True)
    p.add_argument("--restarts", type=int, default=3)
    p.add_argument("--walk-steps", type=int, default=20)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--random", action="store_true", help="every cell from random guesses alone")
    p.add_argument("--set", nargs="*", default=[], help="NLP settings key=value")
    p.add_argument("--figures", default=None, metavar="DIR", help="also write the heat map and COT against speed here")
    a = p.parse_args(argv)
    print(header(), flush=True)
    from amber_opt.library import build_library
    from amber_opt.terrain import parse_terrain
    terrains = [parse_terrain(t) for t in a.terrains]
    t0 = time.time()
    lib = build_library(terrains, a.speeds, a.store, restarts=a.restarts, walk_steps=a.walk_steps,
                        workers=a.workers, continuation=not a.random, **parse_kv(a.set))
    wall = time.time() - t0
    print(lib.table())
    its = np.array([e.iterations for e in lib.entries])
    first = [e.attempts[0] for e in lib.entries if e.attempts]
    cont = [x for x in first if x["start"].startswith("continuation")]
    cont_ok = sum(bool(x["verified"]) for x in cont)
    usable = lib.usable()
    walks = sum(bool(e.walks) for e in usable)
    solve = sum(e.solve_time for e in lib.entries)
    print(f"cells {len(lib)}: usable (converged, verified) {len(usable)}, walking {a.walk_steps} steps {walks}; "
          f"continuation solves {len(cont)}, of which verified {cont_ok}; iterations per cell over all its attempts "
          f"median {np.median(its):.0f}, mean {its.mean():.0f}; solve time summed {solve:.0f} s; this call's wall "
          f"time {wall:.0f} s (0 cells solved if the store was complete)")
    for t in lib.terrains:
        row = [e for e in lib.usable() if e.terrain == t]
        if row:
            best = min(row, key=lambda e: e.cot_motion)
            print(f"  {t:<12} cheapest at {best.speed:g} m/s: COT of the motion {best.cot_motion:.4f}; "
                  + ", ".join(f"{e.speed:g}: {e.cot_motion:.4f}" for e in sorted(row, key=lambda e: e.speed)))
    if a.figures:
        from amber_opt.plots import cot_speed, library_map
        out = Path(a.figures)
        library_map(lib, out=out / "library_map.png")
        cot_speed(lib, out=out / "library_cot_speed.png")
        print(f"wrote {out / 'library_map.png'} and {out / 'library_cot_speed.png'}")


if __name__ == "__main__":
    main()
