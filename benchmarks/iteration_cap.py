"""What an iteration cap would buy and cost, read from the study's records (no solving).

    python benchmarks/iteration_cap.py [--caps 400 500 600 800] [--out benchmarks/results/iteration_cap.txt]

For every terrain of ``results/study200/`` and every cap: the converged (and
verified) runs that needed more iterations than the cap, which the cap would
turn into recorded failures, and the share of the terrain's summed solve time
that would remain. A run above the cap is charged cap / iterations of its
time (the time per iteration of a run is about constant). The study ran with
max_iter = 1000: its capped runs are the ``Maximum_Iterations_Exceeded`` ones.
On stairs a run's iterations add up its softened stage and its final solve,
each capped on its own, so there the table applies the cap to the sum: an
approximation.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header  # noqa: E402

HERE = Path(__file__).resolve().parent
STUDY = HERE / "results" / "study200"


def table(caps) -> str:
    from amber_opt.study import PAPER, slug
    lines = ["| terrain | runs | converged | iterations of converged: median / 90 % / max | share of time in runs at "
             "the cap (1000) | " + " | ".join(f"cap {c}: converged lost (verified), time left" for c in caps) + " |",
             "|---" * (5 + len(caps)) + "|"]
    for name in PAPER:
        path = STUDY / f"{slug(name)}.jsonl"
        if not path.exists():
            continue
        recs = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
        it = np.array([r["iterations"] for r in recs])
        ok = np.array([bool(r["success"]) for r in recs])
        ver = np.array([bool(r.get("verified")) for r in recs])
        st = np.array([r["solve_time"] for r in recs], float)
        total = st.sum()
        capped = st[~ok & (it >= 1000)].sum() / total
        cells = []
        for c in caps:
            left = np.where(it > c, st * c / np.maximum(it, 1), st).sum() / total
            cells.append(f"{int((ok & (it > c)).sum())} ({int((ver & (it > c)).sum())}), {left:.2f}")
        itc = it[ok]
        lines.append(f"| {name} | {len(recs)} | {int(ok.sum())} | {np.median(itc):.0f} / {np.percentile(itc, 90):.0f} / "
                     f"{itc.max()} | {capped:.2f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--caps", type=int, nargs="*", default=[400, 500, 600, 800])
    p.add_argument("--out", default=str(HERE / "results" / "iteration_cap.txt"))
    p.add_argument("--study", default=None, help="study directory (default results/study200, the study of "
                   "record; results/iteration_cap.txt was made from version 0.7.2's, now results/study200_v072)")
    a = p.parse_args(argv)
    if a.study:
        globals()["STUDY"] = Path(a.study).resolve()
    text = (header() + "\n\n" + table(a.caps) + "\n\n(stairs: iterations and the cap over both stages summed, "
            "an approximation; see the docstring)\n")
    print(text)
    Path(a.out).write_text(text)


if __name__ == "__main__":
    main()
