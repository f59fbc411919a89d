"""The study's best gaits in MuJoCo: per terrain, the best verified gait that walks.

    python benchmarks/study200_walk.py [--terrains flat ramp:-0.1 ...] [--steps 20] [--max-tries 8] [--robust]

For each terrain of the study (benchmarks/study200.py), the verified runs are
taken in order of COT; each is solved again from its seed (a run is
deterministic; the COT is checked against the record) unless its gait is
among the kept best (``results/study200/best/``), then walked ``--steps``
steps with ``amber_opt.sim.validate.walk_test`` (default controller; with
--robust also pushes of +-5 N s and torso mass +-10 %). The first that walks
is the terrain's best walking gait; at most --max-tries are tried. One JSON
line per tried gait in ``results/study200/walking.jsonl`` (terrain, rank,
index, seed, cot, reproduced, walk report); a rerun skips what is recorded.
Solving runs in the version of this checkout: a record made under another
version is re-solved here, and ``reproduced`` says whether the COT matched.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, single_thread_env  # noqa: E402

HERE = Path(__file__).resolve().parent
OUT = HERE / "results" / "study200"


def gait_of(name, terrain, r, rec):
    """The kept best gait of ``rec`` if there is one, else the run solved again."""
    from amber_opt import GaitResult
    from amber_opt.study import slug
    from study200 import resolve_run
    for path in sorted((OUT / "best").glob(f"{slug(name)}_*.npz")):
        g = GaitResult.load(path)
        if abs(g.cot - rec["cot"]) <= 1e-9 * max(1.0, rec["cot"]):
            return g, True
    return resolve_run(terrain, r, rec)


def main(argv=None):
    from amber_opt.sim.validate import walk_test
    from amber_opt.study import PAPER, slug
    from amber_opt.sweep import load_sweep
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--terrains", nargs="*", default=list(PAPER))
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--max-tries", type=int, default=8)
    p.add_argument("--robust", action="store_true")
    p.add_argument("--out", default=None, help="study directory (default benchmarks/results/study200)")
    a = p.parse_args(argv)
    if a.out:
        globals()["OUT"] = Path(a.out).resolve()
    single_thread_env()
    print(header(), flush=True)
    log = OUT / "walking.jsonl"
    seen = {}
    if log.exists():
        for line in log.read_text().splitlines():
            if line.strip():
                x = json.loads(line)
                seen[(x["terrain"], x["index"], x["steps_asked"], x["robust_asked"])] = x
    for name in a.terrains:
        store = OUT / "store" / slug(name)
        if not (store / "sweep.json").exists():
            print(f"{name}: no study store yet")
            continue
        r = load_sweep(store)
        ranked = sorted(r.verified, key=lambda x: x["cot"])
        found = None
        for rank, rec in enumerate(ranked[: a.max_tries]):
            k = (name, rec["index"], a.steps, a.robust)
            if k not in seen:
                from amber_opt.terrain import terrain_from_repr
                g, same = gait_of(name, terrain_from_repr(r.params["terrain"]), r, rec)
                rep = walk_test(g, steps=a.steps, robust=a.robust) if g.success else None
                row = dict(terrain=name, rank=rank, index=rec["index"], seed=rec["seed"], cot=rec["cot"],
                           reproduced=same, steps_asked=a.steps, robust_asked=a.robust,
                           **(rep.as_record() if rep else dict(walks=False, sim_reason="did not converge again")))
                with log.open("a") as fh:
                    fh.write(json.dumps(row) + "\n")
                seen[k] = row
            row = seen[k]
            print(f"{name}: rank {rank} run {row['index']} COT {row['cot']:.4f} walks {row['walks']} "
                  f"({row.get('sim_steps')}/{a.steps}{', ' + row['sim_reason'] if row.get('sim_reason') else ''})"
                  + (f" robust {row.get('robust')} {row.get('trials')}" if a.robust else ""), flush=True)
            if row["walks"]:
                found = row
                break
        print(f"{name}: best walking gait " + (f"rank {found['rank']}, COT {found['cot']:.4f} (best verified "
                                                f"{ranked[0]['cot']:.4f})" if found else f"none in the first {a.max_tries}"),
              flush=True)


if __name__ == "__main__":
    main()
