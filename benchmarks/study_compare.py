"""Two studies of the same guesses side by side, run by run (the same run index is the same seed).

    python benchmarks/study_compare.py [--old results/study200_v072] [--new results/study200]

Per terrain, over the runs both stores hold: converged, verified of converged,
iteration caps, median solve time, median COT of the runs converged in both,
and how many of the old study's verify failures converge and verify in the new.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header  # noqa: E402

HERE = Path(__file__).resolve().parent


def compare(old, new) -> dict:
    """Paired figures of two lists of records (by run index)."""
    a = {x["index"]: x for x in old}
    b = {x["index"]: x for x in new}
    both = sorted(set(a) & set(b))
    if any(a[i]["seed"] != b[i]["seed"] for i in both):
        raise ValueError("old/new: the stores' runs have different seeds (not the same guesses)")

    def figs(recs):
        ok = [x for x in recs if x["success"]]
        t = [x["solve_time"] for x in recs if x["solve_time"] == x["solve_time"]]
        return dict(converged=len(ok), verified=sum(bool(x["verified"]) for x in ok),
                    caps=sum(x["status"] == "Maximum_Iterations_Exceeded" for x in recs),
                    median_time=float(np.median(t)) if t else float("nan"))
    fo, fn = figs([a[i] for i in both]), figs([b[i] for i in both])
    conv = [i for i in both if a[i]["success"] and b[i]["success"]]
    ratio = [b[i]["cot"] / a[i]["cot"] for i in conv]
    failed_old = [i for i in both if a[i]["success"] and not a[i]["verified"]]
    fixed = [i for i in failed_old if b[i]["success"] and b[i]["verified"]]
    return dict(runs=len(both), old=fo, new=fn, cot_ratio_median=float(np.median(ratio)) if ratio else float("nan"),
                cot_lower=sum(r < 1 for r in ratio), paired=len(ratio), failed_old=failed_old, fixed=fixed)


def main(argv=None):
    from amber_opt.study import PAPER, slug
    from amber_opt.sweep import load_sweep
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--old", default=str(HERE / "results" / "study200_v072"))
    p.add_argument("--new", default=str(HERE / "results" / "study200"))
    a = p.parse_args(argv)
    print(header())
    print("| terrain | runs in both | converged old / new | verified of converged old / new | iteration caps "
          "old / new | median solve time old / new (s) | COT new / old, median over runs converged in both "
          "(lower in) | old verify failures converged and verified in new |")
    print("|---|---|---|---|---|---|---|---|")
    for name in PAPER:
        so, sn = Path(a.old) / "store" / slug(name), Path(a.new) / "store" / slug(name)
        if not (so / "sweep.json").exists() or not (sn / "sweep.json").exists():
            continue
        c = compare(load_sweep(so).records, load_sweep(sn).records)
        if not c["runs"]:
            continue
        o, n = c["old"], c["new"]
        print(f"| {name} | {c['runs']} | {o['converged']} / {n['converged']} | {o['verified']}/{o['converged']} / "
              f"{n['verified']}/{n['converged']} | {o['caps']} / {n['caps']} | {o['median_time']:.1f} / "
              f"{n['median_time']:.1f} | {c['cot_ratio_median']:.3f} ({c['cot_lower']} of {c['paired']}) | "
              f"{len(c['fixed'])} of {len(c['failed_old'])} |")


if __name__ == "__main__":
    main()
