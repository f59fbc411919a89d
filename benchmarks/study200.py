"""The paper's study at its scale: 200 random guesses on each Table II terrain.

    python benchmarks/study200.py [--n 200] [--chunk 20] [--terrains flat ramp:-0.2 ...] [--workers 2]
        [--git-commit] [--best 3] [--out DIR] [--simulate STEPS] [--preset P] [--set KEY=VALUE ...]

Each terrain is a resumable sweep (amber_opt.sweep, base seed 0, run i from
guess seed run_seed(0, i), the defaults, the paper's nodes) stored without
trajectories (a few kB a run) in ``results/study200/store/<terrain>/``; that
store is the study's truth and is kept under version control, so the study
can be interrupted any number of times, on any machine with a clone, and
resumes where it stopped (a store's identity is the resolved NLP settings,
not the package version: a release that leaves the NLP as it was resumes it;
a terrain's chunks that a later chunk has followed are passed over, so a
resume neither rewrites their summaries nor solves their best gaits again).
The terrains grow together, in rounds of ``--chunk`` runs each, so that an
unfinished study is a balanced piece of every terrain; after each chunk the
records are written to ``results/study200/<terrain>.jsonl`` (one JSON object
per run: seed, status, success, cot, cot_motion, residual, durations, dt,
iterations, solve_time, verified, verify_failed, ...) and, with
``--git-commit``, committed. ``--best K``: after each round, each terrain's K
best verified runs so far are solved again from their seeds (a run is
deterministic; the COT is checked against the record; a kept file of the same
run is not solved again) and saved with their trajectories to
``results/study200/best/<terrain>_<k>.npz``. Each chunk's wall
time is appended to ``results/study200/chunks.jsonl``. The analysis (Fig. 6,
Table II, the paper's statements, how many guesses a user needs, local
optima) is ``benchmarks/study200_report.py``.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, parse_kv, single_thread_env  # noqa: E402
from amber_opt.experiments.store import run_path  # noqa: E402
from amber_opt.study import slug  # noqa: E402

HERE = Path(__file__).resolve().parent
OUT = HERE / "results" / "study200"


def write_records(name, r):
    """The sweep's records as one JSON line each (sorted by index)."""
    path = OUT / f"{slug(name)}.jsonl"
    tmp = path.with_suffix(".jsonl.tmp")
    with tmp.open("w") as fh:
        for rec in r.records:
            fh.write(json.dumps(dict(terrain=name, **rec)) + "\n")
    tmp.replace(path)
    return path


def git_commit(message):
    """Commit the study directory only (other staged work is left alone); a failure
    (a concurrent commit holding the index lock) is reported and retried next chunk."""
    try:
        subprocess.run(["git", "add", "--", str(OUT)], cwd=OUT, check=True, capture_output=True)
        if subprocess.run(["git", "diff", "--cached", "--quiet", "--", str(OUT)], cwd=OUT).returncode != 0:
            subprocess.run(["git", "commit", "-q", "-m", message, "--", str(OUT)], cwd=OUT, check=True,
                           capture_output=True)
    except subprocess.CalledProcessError as e:
        print(f"  (git commit failed, records kept on disk: {e.stderr.decode(errors='replace').strip()})", flush=True)


def resolve_run(terrain, r, rec):
    """Run ``rec`` of sweep ``r`` solved again from its seed with the sweep's parameters (a run is
    deterministic): (GaitResult, whether its COT reproduces the record's)."""
    from amber_opt import solve_gait
    g = solve_gait(terrain, seed=rec["seed"], nodes=tuple(r.params["nodes"]),
                   ipopt_options=dict(r.params["ipopt_options"]), guess=r.params["guess"], **r.params["settings"])
    return g, bool(g.success and abs(g.cot - rec["cot"]) <= 1e-9 * max(1.0, abs(rec["cot"])))


def kept_run(path):
    """The study run index a kept best-gait file was solved from (None: no such file or record)."""
    import numpy as np
    from amber_opt.result import read_meta
    if not path.exists():
        return None
    with np.load(path, allow_pickle=False) as z:
        return (read_meta(z).get("study_record") or {}).get("index")


def save_best(name, terrain, r, k):
    best_dir = OUT / "best"
    best_dir.mkdir(parents=True, exist_ok=True)
    ranked = sorted(r.verified, key=lambda rec: rec["cot"])[:k]
    for j, rec in enumerate(ranked):
        path = best_dir / f"{slug(name)}_{j}.npz"
        if kept_run(path) == rec["index"]:  # kept already; a grown sweep may have a new rank j
            continue
        g, same = resolve_run(terrain, r, rec)
        g.save(path, extra=dict(study_record=rec, reproduced=bool(same)))
        print(f"  best {j}: run {rec['index']} seed {rec['seed']} COT {rec['cot']:.4f} "
              f"({'reproduced' if same else 'NOT reproduced: COT ' + format(g.cot, '.6g')}) -> {path.name}",
              flush=True)


def main(argv=None):
    from amber_opt.study import PAPER
    from amber_opt.sweep import sweep
    from amber_opt.terrain import parse_terrain
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=200, help="runs per terrain (the paper: 200)")
    p.add_argument("--chunk", type=int, default=20, help="runs added per step before records are written")
    p.add_argument("--terrains", nargs="*", default=list(PAPER), help="Table II names (default: all seven)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--nodes", default="21,21,21,5", help="node counts per domain (default: the paper's)")
    p.add_argument("--git-commit", action="store_true", help="commit the study directory after every chunk")
    p.add_argument("--best", type=int, default=3, help="best verified gaits kept per finished terrain")
    p.add_argument("--out", default=None, help="study directory (default benchmarks/results/study200)")
    p.add_argument("--preset", default=None, help="a named preset for every run (amber_opt.presets, e.g. walk); "
                   "a store records it and refuses another")
    p.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                   help="NLP setting overrides for every run (Python literals, e.g. touchdown_speed=0.3); "
                   "a store records them and refuses others")
    p.add_argument("--simulate", type=int, default=0,
                   help="also walk every converged gait this many steps in MuJoCo (sweep(simulate=N); default 0: off)")
    a = p.parse_args(argv)
    if a.out:
        globals()["OUT"] = Path(a.out).resolve()
    single_thread_env()
    print(header(), flush=True)
    OUT.mkdir(parents=True, exist_ok=True)
    nodes = tuple(int(k) for k in a.nodes.split(","))
    try:
        overrides = parse_kv(a.set)
    except ValueError as e:
        p.error(str(e))
    n = 0
    while n < a.n:
        n = min(a.n, n + a.chunk)
        for name in a.terrains:
            terrain = parse_terrain(name)
            store = OUT / "store" / slug(name)
            if run_path(store, n).exists():
                # a resumed study: a later chunk of this terrain has begun, so this one is done and
                # its records, best gaits and chunk time are in the store (summarised again there)
                continue
            t0 = time.time()
            r = sweep(terrain, n=n, seed=0, store=store, workers=a.workers, progress=False, keep_trajectories=False,
                      nodes=nodes, simulate=a.simulate, preset=a.preset, **overrides)
            write_records(name, r)
            if r.solved_now:
                with (OUT / "chunks.jsonl").open("a") as fh:
                    fh.write(json.dumps(dict(terrain=name, n=n, solved_now=r.solved_now, wall=time.time() - t0,
                                             workers=a.workers, date=time.strftime("%Y-%m-%d %H:%M:%S"))) + "\n")
            ok = r.converged
            walked = f", {len(r.walking)} walked {a.simulate} steps" if a.simulate else ""
            print(f"{name}: {n}/{a.n} runs ({r.solved_now} solved now in {time.time() - t0:.0f} s), "
                  f"{len(ok)} converged, {len(r.verified)} verified{walked}, best COT "
                  f"{min((x['cot'] for x in r.verified), default=float('nan')):.4f}", flush=True)
            if a.git_commit and r.solved_now:
                git_commit(f"study200: {name} {n}/{a.n} runs ({len(ok)} converged, {len(r.verified)} verified)")
            if a.best:
                save_best(name, terrain, r, a.best)
                if a.git_commit:
                    git_commit(f"study200: {name} best {a.best} verified gaits with trajectories")


if __name__ == "__main__":
    main()
