"""The paper preset (amber_opt.presets): the d_min fit on flat ground, then Table II under it.

    python benchmarks/paper_preset.py fit [--d-min 0.6 0.8 1.0] [--seeds 4] [--timing fixed cap] [--workers 1]
    python benchmarks/paper_preset.py table2 [--seeds 4] [--timing fixed] [--d-min D] [--workers 1]
    python benchmarks/paper_preset.py report

``fit``: flat ground, Table II's flat durations (fixed, or capped), seeds 0..S-1
at each d_min; the best verified COT per d_min is the fit curve, and PAPER_D_MIN
is where it crosses the paper's 0.096. ``table2``: the seven terrains at the
preset (resolve_preset(..., timing, d_min)), seeds 0..S-1. Every solve is one
JSON line in results/paper_preset.jsonl (key: mode, timing, d_min, terrain,
seed; a rerun solves only missing keys). ``report`` prints both tables.
"""
from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, single_thread_env  # noqa: E402

HERE = Path(__file__).resolve().parent
OUT = HERE / "results" / "paper_preset.jsonl"
KEY = ("mode", "timing", "d_min", "terrain", "seed", "extra")


def run_one(job):
    single_thread_env()
    from amber_opt import solve_gait, verify
    from amber_opt.presets import resolve_preset
    from amber_opt.terrain import parse_terrain
    terrain = parse_terrain(job["terrain"])
    settings = resolve_preset("paper", terrain, timing=job["timing"], d_min=job["d_min"])
    settings.update(json.loads(job["extra"]))
    g = solve_gait(terrain, seed=job["seed"], **settings)
    rep = verify(g) if g.success else None
    return dict(job, status=g.status, success=bool(g.success), cot=float(g.cot), iterations=int(g.iterations),
                solve_time=float(g.solve_time), durations=[float(d) for d in g.durations],
                step_time=float(g.step_time), speed=float(g.speed), travel=float(g.step_length),
                cot_variants=g.cot_variants,
                verified=None if rep is None else bool(rep.ok),
                verify_failed=[] if rep is None else [c.name for c in rep.checks if not c.passed])


def load():
    """Every row, the last one of each key (a --rerun replaces earlier rows)."""
    if not OUT.exists():
        return []
    rows = {}
    for line in OUT.read_text().splitlines():
        if line.strip():
            r = json.loads(line)
            rows[key(r)] = r
    return list(rows.values())


def key(r):
    return tuple(r.get(k, "{}") if k == "extra" else r[k] for k in KEY)


def report(rows):
    import numpy as np

    from amber_opt.study import PAPER
    fit = [r for r in rows if r["mode"] == "fit"]
    if fit:
        print("d_min fit, flat ground, Table II durations (best / median COT of the motion of verified runs; converged, verified):")
        for timing, extra in sorted({(r["timing"], r.get("extra", "{}")) for r in fit}):
            print(f"  timing {timing}, over the preset: {extra}")
            for d in sorted({r["d_min"] for r in fit if (r["timing"], r.get("extra", "{}")) == (timing, extra)}):
                rs = [r for r in fit if (r["timing"], r.get("extra", "{}"), r["d_min"]) == (timing, extra, d)]
                ok = [r for r in rs if r["success"]]
                ver = [r for r in ok if r["verified"]]
                c = [r["cot_variants"].get("motion", r["cot"]) for r in ver]   # the COT of the motion
                b = min(ver, key=lambda r: r["cot"]) if ver else None
                print(f"  {timing:<5} d_min {d:4.2f}: best {min(c) if c else float('nan'):.4f}, median "
                      f"{np.median(c) if c else float('nan'):.4f}; converged {len(ok)}/{len(rs)}, verified "
                      f"{len(ver)}; best travel {b['travel'] if b else float('nan'):.3f} m, step time "
                      f"{b['step_time'] if b else float('nan'):.3f} s")
    tab = [r for r in rows if r["mode"] == "table2"]
    if tab:
        print("\nTable II under the preset (best verified COT; paper's COT and step time):")
        groups = sorted({(r["timing"], r["d_min"], r.get("extra", "{}")) for r in tab})
        for timing, d, extra in groups:
            print(f"  timing {timing}, d_min {d}, over the preset: {extra}")
            for name in PAPER:
                rs = [r for r in tab if (r["timing"], r["d_min"], r.get("extra", "{}")) == (timing, d, extra)
                      and r["terrain"] == name]
                if not rs:
                    continue
                ok = [r for r in rs if r["success"]]
                ver = [r for r in ok if r["verified"]]
                # the best by the optimized quantity: Eq. 11, or with the impact losses under cost_impacts
                impacts = json.loads(extra).get("cost_impacts", False)
                b = min(ver, key=lambda r: r["cot_variants"]["with_impact_losses"] if impacts else r["cot"]) \
                    if ver else None
                cv = (b or {}).get("cot_variants") or {}
                alt = (f"; of the motion {cv.get('motion', float('nan')):.4f}; positive work {cv['positive_work']:.4f}, "
                       f"with impact losses {cv['with_impact_losses']:.4f}" if cv else "")
                print(f"    {name:<16} COT {b['cot'] if b else float('nan'):.4f} (paper {PAPER[name][0]:.3f}){alt}; "
                      f"step time {b['step_time'] if b else float('nan'):.3f} s (paper {PAPER[name][1]:.2f}); "
                      f"converged {len(ok)}/{len(rs)}, verified {len(ver)}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mode", choices=["fit", "table2", "report"])
    p.add_argument("--seeds", type=int, default=4)
    p.add_argument("--d-min", type=float, nargs="*", default=None)
    p.add_argument("--timing", nargs="*", default=None)
    p.add_argument("--terrains", nargs="*", default=None)
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--set", nargs="*", default=[], help="settings over the preset's (a hypothesis), key=value")
    p.add_argument("--rerun", action="store_true",
                   help="solve keys already recorded again (a run is deterministic; rows gain new fields)")
    a = p.parse_args(argv)
    single_thread_env()
    print(header(), flush=True)
    if a.mode == "report":
        report(load())
        return
    from amber_opt.presets import PAPER_D_MIN
    from amber_opt.study import PAPER
    if a.mode == "fit":
        dmins, timings, terrains = a.d_min or [0.6, 0.8, 1.0], a.timing or ["fixed"], ["flat"]
    else:
        dmins, timings, terrains = a.d_min or [PAPER_D_MIN], a.timing or ["fixed"], a.terrains or list(PAPER)
    done = set() if a.rerun else {key(r) for r in load()}
    from _common import parse_kv
    extra = json.dumps(parse_kv(a.set), sort_keys=True)
    jobs = [dict(mode=a.mode, timing=t, d_min=d, terrain=name, seed=s, extra=extra)
            for t in timings for d in dmins for name in terrains for s in range(a.seeds)]
    jobs = [j for j in jobs if key(j) not in done]
    print(f"{len(jobs)} solves to run", flush=True)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(a.workers) as ex:
        for f in as_completed([ex.submit(run_one, j) for j in jobs]):
            r = f.result()
            with OUT.open("a") as fh:
                fh.write(json.dumps(r) + "\n")
            print(f"{r['mode']} {r['timing']} d_min {r['d_min']} {r['terrain']} seed {r['seed']}: {r['status']} "
                  f"COT {r['cot']:.4f} it {r['iterations']} {r['solve_time']:.0f} s verified {r['verified']}",
                  flush=True)
    report(load())


if __name__ == "__main__":
    main()
