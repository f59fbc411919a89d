"""What a warm start from a converged gait does: does IPOPT stay at the optimum it is handed?

    python benchmarks/warm_start.py --seeds 0 1 2 3 [--terrain flat] [--workers 2]

For each seed: the cold solve from the seeded random guess (defaults), then the same NLP solved
again from that converged gait (``initial_guess=gait``, which hands IPOPT the primal point only:
no multipliers, a fresh L-BFGS memory). Prints both solves' iterations, COT of the motion, and how
far the warm solve moved (largest change of any variable, and of the step time). Solves run two
at a time on the two cores, as a sweep runs them.
"""
from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header  # noqa: E402


def one(terrain_text, seed):
    from amber_opt import solve_gait, verify
    from amber_opt.terrain import parse_terrain
    ter = parse_terrain(terrain_text)
    cold = solve_gait(ter, seed=seed)
    warm = solve_gait(ter, initial_guess=cold)
    return dict(seed=seed, cold=(cold.status, cold.iterations, cold.cot_motion, cold.step_time, verify(cold).ok),
                warm=(warm.status, warm.iterations, warm.cot_motion, warm.step_time, verify(warm).ok),
                moved=float(np.abs(warm.x - cold.x).max()))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3])
    p.add_argument("--terrain", default="flat")
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args(argv)
    print(header(), flush=True)
    print(f"{'seed':>4}  {'cold: status':<22} {'it':>5} {'COT':>7} {'T':>6} {'ok':>3}  "
          f"{'warm: status':<22} {'it':>5} {'COT':>7} {'T':>6} {'ok':>3}  moved", flush=True)
    with ProcessPoolExecutor(a.workers) as ex:
        for r in ex.map(one, [a.terrain] * len(a.seeds), a.seeds):
            c, w = r["cold"], r["warm"]
            print(f"{r['seed']:>4}  {c[0]:<22} {c[1]:>5} {c[2]:>7.4f} {c[3]:>6.3f} {int(c[4]):>3}  "
                  f"{w[0]:<22} {w[1]:>5} {w[2]:>7.4f} {w[3]:>6.3f} {int(w[4]):>3}  {r['moved']:.3g}", flush=True)


if __name__ == "__main__":
    main()
