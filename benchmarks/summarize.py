"""Summarise stored benchmark runs (benchmarks/results/solve_flat_*.jsonl) per tag.

    python benchmarks/summarize.py [--curve]

``--curve`` writes the minimum-COM-travel curve (tags default_final and dmin_*)
to benchmarks/results/dmin_curve.json.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

RES = Path(__file__).resolve().parent / "results"


def load():
    out = {}
    for f in sorted(RES.glob("solve_flat_*.jsonl")):
        for line in f.read_text().splitlines():
            if line.strip():
                r = json.loads(line)
                out.setdefault(r.get("tag", f.stem), []).append(r)
    return out


def stats(rows):
    ok = [r for r in rows if r["success"]]
    fam = [r for r in ok if r.get("family")]
    ver = [r for r in ok if r.get("verify_ok")]
    d = dict(runs=len(rows), converged=len(ok), family=len(fam), verified=len(ver))
    if ok:
        ts = [r["solve_time"] for r in ok]
        d.update(median_time=float(np.median(ts)), max_time=float(np.max(ts)),
                 median_iterations=float(np.median([r["iterations"] for r in ok])),
                 cot_min=float(min(r["cot"] for r in ok)), cot_median=float(np.median([r["cot"] for r in ok])))
        best = min(ok, key=lambda r: r["cot"])
        d.update(best_seed=best["seed"], best_step_time=best["step_time"], best_speed=best["speed"],
                 best_durations=best["durations"], best_dt=best["dt"])
    return d


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--curve", action="store_true")
    a = p.parse_args()
    data = load()
    print(f"{'tag':<26}{'conv':>6}{'fam':>5}{'ver':>5}{'runs':>5}{'med s':>8}{'max s':>8}{'med it':>8}{'COT min':>9}{'COT med':>9}")
    for tag, rows in data.items():
        s = stats(rows)
        print(f"{tag:<26}{s['converged']:>6}{s['family']:>5}{s['verified']:>5}{s['runs']:>5}"
              + (f"{s['median_time']:>8.1f}{s['max_time']:>8.1f}{s['median_iterations']:>8.0f}"
                 f"{s['cot_min']:>9.4f}{s['cot_median']:>9.4f}" if s["converged"] else ""))
    if a.curve:
        # the d_min curve: 4 seeds (0-3) per value, the same seeds everywhere
        curve = []
        for tag, rows in data.items():
            if tag == "default_final":
                dmin, rows = 0.5, [r for r in rows if r["seed"] < 4]
            elif tag.startswith("dmin_") and "_n" not in tag[5:]:
                dmin = float(tag[5:])
            else:
                continue
            s = stats(rows)
            s["d_min"] = dmin
            curve.append(s)
        curve.sort(key=lambda s: s["d_min"])
        (RES / "dmin_curve.json").write_text(json.dumps(curve, indent=1))
        print("\nd_min  conv  best COT  step time  speed")
        for s in curve:
            if s["converged"]:
                print(f"{s['d_min']:5.2f} {s['converged']:3d}/{s['runs']}  {s['cot_min']:.4f}   {s['best_step_time']:.3f} s  {s['best_speed']:.3f} m/s")
            else:
                print(f"{s['d_min']:5.2f}   0/{s['runs']}")


if __name__ == "__main__":
    main()
