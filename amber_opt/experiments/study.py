"""The paper's study: Table II (seven terrains) from seeded multi-start sweeps.

:func:`table2` runs (or resumes) one :func:`amber_opt.sweep` per terrain and
returns the comparison with the paper's Table II and its trends;
:func:`format_table2` prints it. Used by ``amber-opt table2`` and
``benchmarks/table2.py``.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..paper import TABLE_II as PAPER  # noqa: F401  (Table II rows; the name the study and CLI use)


def slug(name: str) -> str:
    return name.replace(":", "_").replace(",", "_")


def table2(seeds: int = 10, store="runs/table2", terrains=None, nodes=(21, 21, 21, 5), workers=None,
           executor=None, progress: bool = True, verify_runs: bool = True, log=print, preset: str | None = None,
           simulate: int = 0, **settings) -> dict:
    """Solve (or resume) each terrain from ``seeds`` guesses; rows and trends.

    Each terrain's sweep is stored in ``store/<terrain>`` (base seed 0). The
    best row is the lowest-COT *verified* gait (every converged run is verified
    in its sweep) when ``verify_runs``, else the lowest-COT converged one.
    ``preset``: a named set of settings per terrain (:mod:`amber_opt.presets`).
    ``simulate=N``: every converged run is also walked N steps in MuJoCo (see
    :func:`amber_opt.sweep`) and the best row is the lowest-COT gait that
    walked (and verified); each row also says how many walked.
    """
    from .sweep import sweep
    from ..terrain import parse_terrain
    terrains = list(PAPER) if terrains is None else list(terrains)
    rows, sweeps = [], {}
    for name in terrains:
        terrain = parse_terrain(name)
        t0 = time.time()
        r = sweep(terrain, n=seeds, seed=0, store=Path(store) / slug(name), nodes=nodes, workers=workers,
                  executor=executor, progress=progress, preset=preset, simulate=simulate, **settings)
        sweeps[name] = r
        ok = r.converged
        ver = len(r.verified) if verify_runs else None
        pool = r.verified if verify_runs else ok
        if simulate:
            pool = [x for x in pool if x.get("walks")]
        best = min(pool, key=lambda x: x["cot"]) if pool else None
        paper = PAPER.get(name, (None, None, None))
        row = dict(terrain=name, repr=repr(terrain), runs=r.n, converged=len(ok), verified=ver,
                   counts=r.counts(), wall=time.time() - t0,
                   cot_min=None if best is None else best["cot"],
                   cot_median=None if not ok else float(np.median(r.cots)),
                   step_time=None if best is None else float(sum(best["durations"])),
                   speed=None if best is None else best["speed"],
                   step_length=None if best is None else best["step_length"],
                   dt=None if best is None else best["dt"],
                   durations=None if best is None else best["durations"],
                   best_index=None if best is None else best["index"],
                   best_seed=None if best is None else best["seed"],
                   median_solve_time=None if not ok else float(np.median([x["solve_time"] for x in ok])),
                   paper_cot=paper[0], paper_step_time=paper[1], paper_dt=paper[2],
                   walked=len(r.walking) if simulate else None)
        rows.append(row)
        if log:
            log(f"{name}: {len(ok)}/{r.n} converged, {ver} verified, {row['wall']:.0f} s")
    return dict(seeds=seeds, nodes=list(nodes), settings=settings, preset=preset, simulate=simulate, rows=rows,
                trends=trends(rows), sweeps=sweeps)


def trends(rows) -> list:
    """The paper's trends (Sec. V-B), checked on our best COTs."""
    best = {row["terrain"]: row["cot_min"] for row in rows if row["cot_min"] is not None}
    d4 = {row["terrain"]: row["durations"][3] for row in rows if row["durations"]}
    out = []

    def trend(text, names, test):
        if all(n in best for n in names):
            out.append(dict(trend=text, holds=bool(test()), values={n: best[n] for n in names}))
    trend("COT grows with |alpha| on descent", ["flat", "ramp:-0.1", "ramp:-0.2"],
          lambda: best["flat"] < best["ramp:-0.1"] < best["ramp:-0.2"])
    trend("COT grows with |alpha| on ascent", ["flat", "ramp:0.1", "ramp:0.2"],
          lambda: best["flat"] < best["ramp:0.1"] < best["ramp:0.2"])
    trend("ascent costs more than descent, |alpha| = 0.1", ["ramp:0.1", "ramp:-0.1"],
          lambda: best["ramp:0.1"] > best["ramp:-0.1"])
    trend("ascent costs more than descent, |alpha| = 0.2", ["ramp:0.2", "ramp:-0.2"],
          lambda: best["ramp:0.2"] > best["ramp:-0.2"])
    stairs = [n for n in best if n.startswith("stairs")]
    others = [n for n in best if not n.startswith("stairs")]
    if stairs and others:
        out.append(dict(trend="stairs cost the most",
                        holds=bool(min(best[s] for s in stairs) > max(best[o] for o in others)),
                        values=dict(best)))
    if all(n in d4 for n in ("flat", "ramp:0.2", "ramp:-0.2")):
        out.append(dict(trend="D4 lengthens on the steepest ramps",
                        holds=bool(min(d4["ramp:0.2"], d4["ramp:-0.2"]) > 10 * max(d4["flat"], 1e-5)),
                        values={n: d4[n] for n in ("flat", "ramp:0.2", "ramp:-0.2")}))
    return out


def format_table2(res: dict) -> str:
    walk = bool(res.get("simulate"))
    lines = (["best gaits among those that walked {} steps in MuJoCo".format(res["simulate"])] if walk else []) + [
        "terrain          | COT best (median) | paper | step time ours / paper (s) | speed (m/s) | "
        "dt per domain of the best (s)     | converged | verified" + (" | walked" if walk else "")]
    for row in res["rows"]:
        pc = "-" if row["paper_cot"] is None else f"{row['paper_cot']:.3f}"
        pt = "-" if row["paper_step_time"] is None else f"{row['paper_step_time']:.2f}"
        if row["cot_min"] is None:
            why = ("none converged" if not row["converged"] else
                   "none walked" if walk and row["verified"] != 0 else "none verified")
            ver = "-" if row["verified"] is None else row["verified"]
            lines.append(f"{row['terrain']:<16} | {why:<17} | {pc} | - / {pt} | - | - | "
                         f"{row['converged']}/{row['runs']} | {ver}" + (f" | {row['walked']}" if walk else ""))
            continue
        dt = ", ".join(f"{d:.3g}" for d in row["dt"])
        lines.append(f"{row['terrain']:<16} | {row['cot_min']:.3f} ({row['cot_median']:.3f})     | {pc} | "
                     f"{row['step_time']:.2f} / {pt}                | {row['speed']:.3f}       | "
                     f"[{dt}] | {row['converged']}/{row['runs']} | {row['verified']}"
                     + (f" | {row['walked']}" if walk else ""))
    lines.append("")
    lines.append("the paper's trends on our best gaits:")
    if not res["trends"]:
        lines.append("  none can be checked from these terrains (the ramp trends need flat and the ramps "
                     "of one slope sign or magnitude, the stairs trend stairs and one other terrain)")
    for t in res["trends"]:
        vals = ", ".join(f"{k} {v:.4g}" for k, v in t["values"].items())
        lines.append(f"  {'holds' if t['holds'] else 'FAILS'}  {t['trend']}: {vals}")
    return "\n".join(lines)
