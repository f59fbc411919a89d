"""Screen NLP settings by the motion they give: seeded solves on one terrain, each gait judged by
its motion between the nodes (amber_opt.motion), not by its node figures.

    python benchmarks/motion_screen.py TAG TERRAIN SEEDS [SETTINGS_JSON [NODES_JSON]] [--keep]
    python benchmarks/motion_screen.py sub4 flat 0-9 '{"power_subintervals": 4}'
    python benchmarks/motion_screen.py n41 flat 0-3 '{"power_subintervals": 4}' '[41, 41, 41, 5]'

SEEDS: guess seeds, ``A-B`` (inclusive) or a comma list. Two solves share the two cores (a process pool of
2, as a sweep runs them). Prints one line per run: iterations, solve time, the reported COT, the
COT of the motion and their ratio, the largest between-node dynamics residual (all rows; joints
alone), the velocity defect, the energy balance over the step (relative), whether every verify()
check passes, the domain durations and where the residual peaks; then medians. Appends each run
to RESULTS/motion_screen_TAG.jsonl and saves its gait to RESULTS/motion_screen_TAG/ (RESULTS: the
environment variable AMBER_OPT_RESULTS, default ./results) when ``--keep`` is given.
"""
from __future__ import annotations

import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, single_thread_env  # noqa: E402


def run(seed, terrain, settings, nodes, keep):
    single_thread_env()
    from amber_opt import solve_gait, verify
    from amber_opt.terrain import parse_terrain
    g = solve_gait(parse_terrain(terrain), seed=seed, nodes=nodes, **settings)
    if keep:
        keep.mkdir(parents=True, exist_ok=True)
        g.save(keep / f"seed_{seed}.npz")
    out = dict(seed=seed, success=g.success, status=g.status, it=g.iterations, time=g.solve_time, cot=g.cot)
    if g.success:
        r = g.motion()
        rep = verify(g)
        out.update(motion=r.cot, ratio=r.cot / g.cot, res=r.residual, resj=r.residual_joints, vdef=r.velocity_defect,
                   bal=r.balance_total / r.energy_scale, sim_gap=r.sim_q_gap, ok=rep.ok,
                   failed=[c.name for c in rep.checks if not c.passed], where=r.where,
                   dur=[round(float(d), 3) for d in g.durations])
    return out


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    keep = "--keep" in argv
    argv = [a for a in argv if a != "--keep"]
    if len(argv) < 3:
        sys.exit(__doc__)
    tag, terrain = argv[0], argv[1]
    a, _, b = argv[2].partition("-")
    seeds = list(range(int(a), int(b) + 1)) if b else [int(x) for x in argv[2].split(",")]
    settings = json.loads(argv[3]) if len(argv) > 3 else {}
    nodes = tuple(json.loads(argv[4])) if len(argv) > 4 else (21, 21, 21, 5)
    results = Path(os.environ.get("AMBER_OPT_RESULTS", "results"))
    results.mkdir(parents=True, exist_ok=True)
    print(header())
    print(f"terrain {terrain}, seeds {seeds}, settings {settings}, nodes {nodes}")
    rows, t0 = [], time.time()
    with ProcessPoolExecutor(2) as ex:
        futs = [ex.submit(run, s, terrain, settings, nodes, results / f"motion_screen_{tag}" if keep else None)
                for s in seeds]
        for f in as_completed(futs):
            r = f.result()
            rows.append(r)
            with (results / f"motion_screen_{tag}.jsonl").open("a") as fh:
                fh.write(json.dumps(dict(r, tag=tag, terrain=terrain, settings=settings, nodes=nodes)) + "\n")
            if r["success"]:
                print(f"{tag} seed {r['seed']:2d} it {r['it']:4d} {r['time']:6.1f}s cot {r['cot']:.4f} motion "
                      f"{r['motion']:.4f} x{r['ratio']:.2f} res {r['res']:6.1f} resj {r['resj']:5.1f} vdef "
                      f"{r['vdef']:.2f} bal {r['bal']:+.4f} sim gap {r['sim_gap']:.3f} ok {r['ok']} "
                      f"dur {r['dur']} {r['where']}", flush=True)
            else:
                print(f"{tag} seed {r['seed']:2d} {r['status']} it {r['it']} {r['time']:.1f}s", flush=True)
    ok = [r for r in rows if r["success"]]
    if ok:
        med = lambda k: float(np.median([r[k] for r in ok]))  # noqa: E731
        print(f"{tag}: {len(ok)}/{len(rows)} converged, {sum(r['ok'] for r in ok)} pass verify; median COT "
              f"{med('cot'):.4f}, of the motion {med('motion'):.4f}, ratio {med('ratio'):.2f} (max "
              f"{max(r['ratio'] for r in ok):.2f}); residual {med('res'):.1f} (max {max(r['res'] for r in ok):.1f}); "
              f"iterations {med('it'):.0f}; solve {med('time'):.1f} s; best motion {min(r['motion'] for r in ok):.4f}; "
              f"wall {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
