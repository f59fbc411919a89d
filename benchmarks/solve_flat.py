"""Flat ground (or --terrain) at paper nodes from seeded random guesses: convergence, time, COT.

    python benchmarks/solve_flat.py --seeds 20 --workers 2 [--set transcription=index1 ...]
        [--ipopt key=value ...] [--guess rand|structured|uniform] [--tag NAME] [--terrain ramp:0.1]

Prints one line per run and a summary; appends every run as one JSON line to
benchmarks/results/solve_flat_<tag>.jsonl (an interrupted run keeps what
finished). The paper's best flat COT is 0.096 (Table II).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, parse_kv, single_thread_env  # noqa: E402

PAPER_COT = 0.096


def run_one(seed, nodes, guess, settings, ipopt, stages=None, scaling=True, terrain="flat"):
    single_thread_env()
    from amber_opt import solve_gait, verify
    from amber_opt.terrain import parse_terrain
    g = solve_gait(parse_terrain(terrain), seed=seed, nodes=nodes, guess=guess, ipopt_options=ipopt, stages=stages,
                   scaling=scaling, **settings)
    rep = verify(g) if g.success else None
    mo = g.motion() if g.success else None
    return dict(seed=seed, success=g.success, status=g.status, iterations=g.iterations, solve_time=g.solve_time,
                cot=g.cot, cot_motion=mo.cot if mo else None, residual=mo.residual if mo else None,
                energy_balance=mo.balance_total / mo.energy_scale if mo else None,
                sim_q_gap=mo.sim_q_gap if mo else None, dt=list(map(float, g.dt)), durations=list(map(float, g.durations)),
                step_time=g.step_time, speed=g.speed, step_length=g.step_length,
                callback_time=g.stats.get("callback_time"), regularized=g.stats.get("regularized_iterations"),
                restoration=g.stats.get("restoration_iterations"), max_violation=g.max_violation,
                final_inf_pr=g.stats.get("final_inf_pr"), final_inf_du=g.stats.get("final_inf_du"),
                family=bool(g.success and min(g.durations[:3]) >= 0.05 - 1e-6),
                verify_ok=None if rep is None else rep.ok,
                verify={c.name: c.value for c in rep.checks} if rep else None,
                verify_failed=[c.name for c in rep.checks if not c.passed] if rep else None)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--nodes", default="21,21,21,5")
    p.add_argument("--guess", default="rand")
    p.add_argument("--set", nargs="*", default=[], help="NLP settings key=value")
    p.add_argument("--ipopt", nargs="*", default=[], help="IPOPT options key=value")
    p.add_argument("--tag", default="default")
    p.add_argument("--terrain", default="flat", help="flat | ramp:ALPHA | stairs:H[,W[,PROFILE]]")
    p.add_argument("--scaling", default="basic", help="basic | none")
    p.add_argument("--stage", nargs="*", default=[], action="append",
                   help="a preliminary stage: settings key=value (repeat --stage for more)")
    a = p.parse_args(argv)
    print(header())
    nodes = tuple(int(k) for k in a.nodes.split(","))
    settings, ipopt = parse_kv(a.set), parse_kv(a.ipopt)
    print(f"settings: {settings}  ipopt: {ipopt}  guess: {a.guess}  nodes: {nodes}  stages: {a.stage}")
    out = Path(__file__).resolve().parent / "results" / f"solve_flat_{a.tag}.jsonl"
    rows = []
    t0 = time.time()
    seeds = range(a.first_seed, a.first_seed + a.seeds)
    with ProcessPoolExecutor(a.workers) as ex:
        stages = [parse_kv(st) for st in a.stage] or None
        sc = False if a.scaling == "none" else a.scaling
        futs = {ex.submit(run_one, s, nodes, a.guess, settings, ipopt, stages, sc, a.terrain): s for s in seeds}
        for f in as_completed(futs):
            r = f.result()
            r.update(tag=a.tag, terrain=a.terrain, settings=settings, ipopt=ipopt, guess=a.guess, nodes=list(nodes), stages=a.stage,
                     scaling=a.scaling)
            rows.append(r)
            with out.open("a") as fh:
                fh.write(json.dumps(r) + "\n")
            mo = (f"motion {r['cot_motion']:.4f} ({r['cot_motion'] / r['cot']:.3f}x) residual {r['residual']:.2f} "
                  f"balance {r['energy_balance']:+.1e} sim gap {r['sim_q_gap']:.1e}" if r["success"] else "")
            print(f"seed {r['seed']:3d} {r['status']:<34} it {r['iterations']:5d} {r['solve_time']:7.1f} s "
                  f"COT {r['cot']:.4f} {mo} dur {[round(d, 3) for d in r['durations']]} "
                  f"verify {r['verify_ok']}", flush=True)
    wall = time.time() - t0
    ok = [r for r in rows if r["success"]]
    fam = [r for r in ok if r["family"]]
    import numpy as np
    print(f"\nconverged {len(ok)}/{len(rows)} (in the paper's family: {len(fam)}), wall {wall:.0f} s with {a.workers} workers")
    from collections import Counter
    print("statuses:", dict(Counter(r["status"] for r in rows)))
    if ok:
        ts = np.array([r["solve_time"] for r in ok]); its = np.array([r["iterations"] for r in ok])
        cots = np.array([r["cot"] for r in ok])
        cb = np.array([r["callback_time"] / r["solve_time"] for r in ok])
        print(f"solve time of converged: median {np.median(ts):.1f} s, max {ts.max():.1f} s; iterations median {np.median(its):.0f}; "
              f"{1e3 * np.median(ts / np.maximum(its, 1)):.1f} ms/iteration; callbacks {100 * np.median(cb):.0f}% of the time")
        best = min(ok, key=lambda r: r["cot"])
        print(f"COT min {cots.min():.4f} / median {np.median(cots):.4f} / max {cots.max():.4f}  (paper best 0.096)")
        ratio = np.array([r["cot_motion"] / r["cot"] for r in ok])
        res = np.array([r["residual"] for r in ok])
        bal = np.array([abs(r["energy_balance"]) for r in ok])
        print(f"of the motion: COT ratio motion/reported median {np.median(ratio):.3f}, max {ratio.max():.3f}; "
              f"between-node residual median {np.median(res):.2f}, max {res.max():.2f} N m; "
              f"|energy balance| max {bal.max():.1e}")
        print(f"best gait: seed {best['seed']}, dt {[round(d, 5) for d in best['dt']]}, step time {best['step_time']:.3f} s, "
              f"speed {best['speed']:.3f} m/s")
        print(f"verified: {sum(1 for r in ok if r['verify_ok'])}/{len(ok)}"
              + "".join(f"; seed {r['seed']} fails {', '.join(r['verify_failed'])}" for r in ok if not r["verify_ok"]))
    ts_all = np.array([r["solve_time"] for r in rows])
    print(f"solve time of all runs: median {np.median(ts_all):.1f} s, mean {ts_all.mean():.1f} s, "
          f"90% {np.percentile(ts_all, 90):.1f} s, max {ts_all.max():.1f} s")
    # what an iteration cap would cost: a run is deterministic, so a capped run is this run cut at
    # the cap (its time scaled by the share of iterations it keeps)
    for cap in (500, 800, 1000, 1500):
        lost = [r for r in ok if r["iterations"] > cap]
        t_cap = np.array([r["solve_time"] * min(1.0, cap / max(r["iterations"], 1)) for r in rows])
        print(f"  cap at {cap:4d} iterations: {len(ok) - len(lost)}/{len(rows)} converged "
              f"(loses {len(lost)}), mean time {t_cap.mean():.1f} s, median {np.median(t_cap):.1f} s")


if __name__ == "__main__":
    main()
