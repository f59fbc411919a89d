"""What a warm start from a converged gait does, from its point alone and with its multipliers.

    python benchmarks/warm_start.py --seeds 0 1 2 3 [--terrain flat] [--set d_min=0.5 speed=0.65]
        [--to speed=0.6 speed=0.7 terrain=ramp:0.05] [--workers 2]

For each seed: the cold solve from the seeded random guess (``--set`` settings), then from that
converged gait: the same NLP solved again from its primal point alone (the gait's multipliers
dropped: IPOPT pushes the point off its bounds and starts its multipliers afresh) and with its
multipliers (:func:`amber_opt.solve.solve_gait`'s default for a gait of the same NLP size:
``warm_start_init_point``); and for each ``--to`` target (a setting, or ``terrain=``), a
continuation solve both ways. Prints iterations, COT of the motion and whether each verifies.
Solves run two seeds at a time on the two cores, as a sweep runs them.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, parse_kv  # noqa: E402


def one(terrain_text, settings, targets, seed):
    from amber_opt import solve_gait, verify
    from amber_opt.terrain import parse_terrain
    ter = parse_terrain(terrain_text)

    def fig(g):
        return (g.status, g.iterations, g.cot_motion, bool(g.success and verify(g).ok))
    cold = solve_gait(ter, seed=seed, **settings)
    point = dataclasses.replace(cold, mult_g=None, mult_x_L=None, mult_x_U=None)
    rows = [("cold", fig(cold), None), ("same NLP", fig(solve_gait(ter, initial_guess=point, **settings)),
                                        fig(solve_gait(ter, initial_guess=cold, **settings)))]
    for key, val in targets:
        kw = dict(settings)
        t = ter
        if key == "terrain":
            t = parse_terrain(val)
        else:
            kw[key] = val
        rows.append((f"to {key}={val}", fig(solve_gait(t, initial_guess=point, **kw)),
                     fig(solve_gait(t, initial_guess=cold, **kw))))
    return seed, rows


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3])
    p.add_argument("--terrain", default="flat")
    p.add_argument("--set", nargs="*", default=[], help="NLP settings key=value of every solve")
    p.add_argument("--to", nargs="*", default=[], help="continuation targets key=value (a setting, or terrain=)")
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args(argv)
    print(header(), flush=True)
    settings = parse_kv(a.set)
    targets = []
    for item in a.to:
        k, _, v = item.partition("=")
        targets.append((k, v if k == "terrain" else parse_kv([item])[k]))
    print(f"{'seed':>4}  {'solve':<22} {'point alone: status':<28} {'it':>5} {'COT':>7} {'ok':>3}   "
          f"{'with multipliers':<28} {'it':>5} {'COT':>7} {'ok':>3}", flush=True)
    with ProcessPoolExecutor(a.workers) as ex:
        futs = [ex.submit(one, a.terrain, settings, targets, s) for s in a.seeds]
        for f in futs:
            seed, rows = f.result()
            for name, pt, mu in rows:
                line = f"{seed:>4}  {name:<22} {pt[0]:<28} {pt[1]:>5} {pt[2]:>7.4f} {int(pt[3]):>3}"
                if mu is not None:
                    line += f"   {mu[0]:<28} {mu[1]:>5} {mu[2]:>7.4f} {int(mu[3]):>3}"
                print(line, flush=True)


if __name__ == "__main__":
    main()
