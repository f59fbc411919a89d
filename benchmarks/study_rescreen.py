"""Solve study runs again from their seeds with setting overrides, and show what verify says.

    python benchmarks/study_rescreen.py TERRAIN RUNS [KEY=VALUE ...] [--study DIR] [--by-hand]
        [--warm "{'mu_init': 1e-4}"] [--ipopt max_iter=6000 ...]

TERRAIN is a Table II name (``stairs:-0.1,0.5``), RUNS a comma list of run
indices of that terrain's study store (``results/study200`` by default), and
each KEY=VALUE a setting override (a Python literal: ``slip_band=1e-4``,
``refine=0``). Every run is solved from its recorded seed with the store's
nodes, IPOPT options, guess kind and settings, the overrides on top; its
status, iterations, COT (beside the record's) and time are printed, and the
checks of ``verify`` that fail (with penetration, drift and sliding always).
``--preset P`` solves with a named preset on top (``walk``: the toe-roll cap);
``--walk N`` also walks every converged gait N steps in MuJoCo (``walk_test``);
``--ipopt KEY=VALUE ...`` overrides the store's IPOPT options (``max_iter=6000
max_wall_time=1e6``: do the runs that stopped at the cap converge, and where?);
``--jsonl FILE`` appends one JSON line per run (status, iterations, COT and COT
of the motion beside the record's, durations, speed, verified, the solves of
``restarts_at_cap=K`` and the walk report).

``--by-hand``: when a converged run fails ``verify``, solve it again from its
gait with 2 s + 1 between-node samples (and ``band_between_nodes`` when it
failed drift), IPOPT options updated by ``--warm``: the refinement step
before ``Settings.refine`` did it inside ``solve_gait``
(``results/refine_screen.txt``).
"""
from __future__ import annotations

import argparse
import ast
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, parse_kv, single_thread_env  # noqa: E402

HERE = Path(__file__).resolve().parent


def show(rep, always=("penetration", "active-point drift", "active-point sliding")):
    for c in rep.checks:
        if not c.passed or c.name in always:
            print("   ", c, flush=True)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("terrain")
    p.add_argument("runs", help="comma-separated run indices")
    p.add_argument("overrides", nargs="*", help="KEY=VALUE setting overrides (Python literals)")
    p.add_argument("--study", default=str(HERE / "results" / "study200"))
    p.add_argument("--by-hand", action="store_true")
    p.add_argument("--warm", default=None, help="IPOPT options of the by-hand refinement solve (a dict literal)")
    p.add_argument("--preset", default=None, help="a named preset on top of the store's settings (e.g. walk)")
    p.add_argument("--walk", type=int, default=0, help="also walk every converged gait this many steps in MuJoCo")
    p.add_argument("--jsonl", default=None, help="append one JSON line per run to this file")
    p.add_argument("--ipopt", nargs="*", default=[], metavar="KEY=VALUE",
                   help="IPOPT option overrides on top of the store's (Python literals, e.g. max_iter=6000)")
    a = p.parse_args(argv)
    single_thread_env()
    from amber_opt import solve_gait, verify
    from amber_opt.nlp.settings import Settings
    from amber_opt.study import slug
    from amber_opt.sweep import load_sweep
    from amber_opt.terrain import parse_terrain
    try:
        over, ipo = parse_kv(a.overrides), parse_kv(a.ipopt)
    except ValueError as e:
        p.error(str(e))
    try:
        idxs = [int(i) for i in a.runs.split(",")]
    except ValueError:
        p.error(f"runs: expected comma-separated integers, got {a.runs!r}")
    warm = ast.literal_eval(a.warm) if a.warm else {}
    print(header(), flush=True)
    study = Path(a.study)
    r = load_sweep(study / "store" / slug(a.terrain))
    recs = {x["index"]: x for x in r.records}
    terrain = parse_terrain(a.terrain)
    nodes, opts = tuple(r.params["nodes"]), dict(r.params["ipopt_options"], **ipo)
    for i in idxs:
        if i not in recs:
            p.error(f"runs: run {i} is not in the store {study / 'store' / slug(a.terrain)}")
        rec = recs[i]
        st = dict(r.params["settings"]); st.update(over)
        t0 = time.time()
        g = solve_gait(terrain, seed=rec["seed"], nodes=nodes, ipopt_options=opts, guess=r.params["guess"],
                       preset=a.preset, **st)
        rep = verify(g) if g.success else None
        row = dict(terrain=a.terrain, run=i, seed=rec["seed"], overrides=over, preset=a.preset,
                   study_cot=rec["cot"], study_sim_steps=rec.get("sim_steps"), success=bool(g.success),
                   status=g.status, cot=float(g.cot), wall=time.time() - t0,  # solve and verify
                   iterations=int(g.iterations), study_iterations=rec.get("iterations"), ipopt=ipo,
                   cot_motion=float(g.cot_motion) if g.success else None, speed=float(g.speed),
                   durations=[float(d) for d in g.durations], verified=None if rep is None else bool(rep.ok),
                   restarts=g.stats.get("restarts"))
        rounds = [x["refined"] for x in g.stats.get("refine", [])]
        restarts = [(x["status"], x["iterations"]) for x in g.stats.get("restarts", [])]
        print(f"run {i} over {over}: {g.status} it {g.iterations} cot {g.cot:.4f} (record {rec['cot']:.4f}) "
              f"{time.time() - t0:.0f} s verified {rep.ok if rep else None}"
              + (f" refine checks {rounds}" if rounds else "")
              + (f" solves (restarts_at_cap) {restarts}" if len(restarts) > 1 else ""), flush=True)
        if a.walk and g.success:
            from amber_opt.sim.validate import walk_test
            row.update(walk_test(g, steps=a.walk).as_record())
            print(f"  walked {a.walk} steps: {row['walks']} ({row['sim_steps']}/{a.walk}) {row['sim_reason']}",
                  flush=True)
        if a.jsonl:
            with open(a.jsonl, "a") as fh:
                fh.write(json.dumps(row) + "\n")
        if rep is None:
            continue
        show(rep)
        if a.by_hand and not rep.ok:
            s = Settings.from_kwargs(**st).samples_between_nodes(terrain)
            st2 = dict(st, midpoint_samples=2 * s + 1, refine=0)
            if not rep["active-point drift"].passed:
                st2["band_between_nodes"] = True
            t1 = time.time()
            g2 = solve_gait(terrain, nodes=nodes, initial_guess=g, ipopt_options=dict(opts, **warm), **st2)
            rep2 = verify(g2) if g2.success else None
            print(f"  by hand, {2 * s + 1} samples{' + band between nodes' if 'band_between_nodes' in st2 else ''}: "
                  f"{g2.status} it {g2.iterations} cot {g2.cot:.4f} {time.time() - t1:.0f} s "
                  f"verified {rep2.ok if rep2 else None}", flush=True)
            if rep2 is not None:
                show(rep2)


if __name__ == "__main__":
    main()
