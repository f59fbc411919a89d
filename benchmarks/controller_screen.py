"""Saved gaits walked under controller variants: which OutputController settings walk more of them.

    python benchmarks/controller_screen.py GAIT.npz [GAIT.npz ...] --variant "kp=150.0 kd=25.0"
        --variant "kp=250.0 kd=35.0" [--steps 20] [--robust] [--workers 1] [--tag NAME]

Every gait file (a ``GaitResult.save`` file: the study's kept best gaits, the
walking benchmark's cached seeds) is walked with ``walk_test`` (20 steps in
MuJoCo; with --robust also pushes of +-5 N s and torso mass +-10 %, 10 steps
each) once per --variant, each variant a set of ``OutputController``
arguments (an empty string: the defaults of this checkout). Nothing is solved,
so variants compare on the same gaits. One JSON line per (gait, variant) in
``results/controller_<tag>.jsonl``; a summary per variant at the end.
"""
from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, parse_kv, single_thread_env  # noqa: E402

HERE = Path(__file__).resolve().parent


def walk_one(path, variant, steps, robust):
    single_thread_env()
    from amber_opt import GaitResult
    from amber_opt.sim import OutputController
    from amber_opt.sim.validate import walk_test
    g = GaitResult.load(path)
    rep = walk_test(g, steps=steps, robust=robust, controller=OutputController(**variant))
    return dict(gait=str(path), cot=float(g.cot), terrain=repr(g.terrain), controller=variant, **rep.as_record())


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("gaits", nargs="+")
    p.add_argument("--variant", action="append", default=None,
                   help='OutputController arguments "k=v k=v" (repeat; "" = the defaults)')
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--robust", action="store_true")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--tag", default="screen")
    a = p.parse_args(argv)
    single_thread_env()
    print(header(), flush=True)
    variants = [parse_kv(v.split()) for v in (a.variant or [""])]
    missing = [g for g in a.gaits if not Path(g).is_file()]
    if missing:
        p.error(f"gaits: no such file {missing[0]!r}")
    out = HERE / "results" / f"controller_{a.tag}.jsonl"
    jobs = [(g, v) for v in variants for g in a.gaits]
    rows = []
    with ProcessPoolExecutor(a.workers) as ex:
        futs = [ex.submit(walk_one, g, v, a.steps, a.robust) for g, v in jobs]
        for (g, v), f in zip(jobs, futs):
            r = f.result()
            r.update(tag=a.tag, steps_asked=a.steps, robust_asked=a.robust)
            rows.append(r)
            with out.open("a") as fh:
                fh.write(json.dumps(r) + "\n")
            trials = f" robust {r['robust']} {r['trials']}" if a.robust else ""
            print(f"{v} {Path(g).parent.name}/{Path(g).name} COT {r['cot']:.4f}: {r['sim_steps']}/{a.steps}"
                  f"{' ' + r['sim_reason'] if r['sim_reason'] else ''}"
                  f"{' [' + r['sim_cause'] + ': ' + r['sim_cause_detail'] + ']' if r.get('sim_cause') else ''}"
                  f"{trials}", flush=True)
    print()
    for v in variants:
        rs = [r for r in rows if r["controller"] == v]
        line = f"{v or 'defaults'}: walk {a.steps} steps {sum(r['walks'] for r in rs)}/{len(rs)}"
        if a.robust:
            line += f", robust {sum(bool(r['robust']) for r in rs)}/{len(rs)}"
        print(line)


if __name__ == "__main__":
    main()
