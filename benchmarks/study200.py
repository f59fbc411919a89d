"""The paper's study at its scale: 200 random guesses on each Table II terrain.

    python benchmarks/study200.py [--n 200] [--chunk 20] [--terrains flat ramp:-0.2 ...] [--workers 2]
        [--git-commit] [--best 3] [--out DIR] [--simulate STEPS] [--preset P] [--set KEY=VALUE ...]

Each terrain is a resumable sweep (amber_opt.sweep, base seed 0, run i from
guess seed run_seed(0, i), the defaults, the paper's nodes) stored without
trajectories (a few kB a run) in ``results/study200/store/<terrain>/``; that
store is the study's truth and is kept under version control, so the study
can be interrupted any number of times, on any machine with a clone, and
resumes where it stopped. The sweep grows in chunks of ``--chunk`` runs;
after each chunk the records are written to ``results/study200/<terrain>.jsonl``
(one JSON object per run: seed, status, success, cot, durations, dt,
iterations, solve_time, verified, verify_failed, ...) and, with
``--git-commit``, committed. ``--best K``: once a terrain has all its runs,
its K best verified runs are solved again from their seeds (a run is
deterministic; the COT is checked against the record) and saved with their
trajectories to ``results/study200/best/<terrain>_<k>.npz``. Each chunk's wall
time is appended to ``results/study200/chunks.jsonl``. The analysis (Fig. 6,
Table II, the paper's statements, how many guesses a user needs, local
optima) is ``benchmarks/study200_report.py``.

Version pin: a store records the package version it was made with, and a
sweep refuses to resume it under another (``StoreMismatch``); to resume a
store after a version change, run this script from that version's tree,
writing into the checkout::

    mkdir -p /tmp/tree && git archive <commit> | tar xf - -C /tmp/tree && \
    PYTHONPATH=/tmp/tree python /tmp/tree/benchmarks/study200.py --git-commit \
        --out /path/to/checkout/benchmarks/results/<study dir>

The studies in ``results/``:

* ``study200/``: version 0.8.0 (slip rows and between-node refinement by
  default; commits c70e1e9 to 89cb578), the study of record, 200 runs on all
  seven terrains. It was run as ``study200_v080/`` with the below-bar
  terrains first (``--terrains stairs:-0.1,0.5 ramp:0.2 stairs:0.08,0.5 flat
  ramp:-0.1 ramp:-0.2 ramp:0.1``).
* ``study200_v072/``: the first complete study (flat and ramps version 0.5.0,
  commit 3de8562; stairs version 0.7.2, 9 between-node samples on the
  stairs in every stage). Superseded stairs attempts: 0.5.0's in
  ``study200_v050_stairs/``, 0.7.0's in ``study200_v070_stairs/``.
* ``study200_v090/``: version 0.9.0 (the hip-speed margin
  ``hip_speed_min=0.3`` and the controller gains kp 200 / kd 30 by default),
  run with ``--simulate 20`` so that every converged run also records whether
  it walks 20 steps in MuJoCo and why it stopped; in pieces (``--n 40`` /
  ``--n 20`` first, ``--best 0`` until a terrain has its 200). ``study200_v090_walk/``:
  the same under ``--preset walk`` (the toe-roll cap on top).
* ``study200_v0100/``: version 0.10.0 (the toe-roll cap ``toe_roll_max=0.3`` by
  default on top of the margin; the NLP of 0.9.0's walk preset), ``--simulate 20``,
  in pieces like 0.9.0's.
* ``study200_v0110/``: version 0.11.0 on the AMD EPYC (AVX2) machine, Ramp(0.2)
  runs 0-19 and Ramp(-0.2) (benchmarks/README.md, "Version 0.11.0").
* ``study200_v0120/``: version 0.12.0 on the same machine, a piece of every
  Table II terrain (runs 0-9; Ramp(0.2) runs 0-99), ``--simulate 20 --best 1``:
  the table of "Version 0.13.0" in benchmarks/README.md. ``study200_v0120_hip05/``
  (Ramp(0.2), ``--set hip_speed_min=0.5``) and ``study200_v0120_r01_hip05/``
  (Ramp(0.1), the same) measured the ascent margin before it became a default.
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
    for name in a.terrains:
        terrain = parse_terrain(name)
        store = OUT / "store" / slug(name)
        n = 0
        while n < a.n:
            n = min(a.n, n + a.chunk)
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
