"""Are the study's best gaits tight optima? Each is solved again from itself, with its multipliers.

    python benchmarks/polish.py [FILES ...] [--ipopt tol=1e-5 ...]

IPOPT stops at ``tol`` 1e-3 (scaled), so a converged gait may sit short of its local optimum. A
second solve of the very same NLP from the gait's point and multipliers
(``solve_gait(terrain, initial_guess=gait, nodes=..., **gait.settings)``, the warm start :mod:`amber_opt.solve` uses for the
same NLP) shows how far: its iterations, the COT and the COT of the motion before and after, and
whether the result verifies. Default files: ``results/study200/best/*.npz`` that carry multipliers
(gaits saved before multipliers were kept are listed and skipped). ``--ipopt`` options apply to
the second solve (a tighter ``tol``, say).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, parse_kv  # noqa: E402

HERE = Path(__file__).resolve().parent


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("files", nargs="*")
    p.add_argument("--ipopt", nargs="*", default=[], help="IPOPT options of the second solve, key=value")
    a = p.parse_args(argv)
    from amber_opt import GaitResult, solve_gait, verify
    print(header(), flush=True)
    files = [Path(f) for f in a.files] or sorted((HERE / "results" / "study200" / "best").glob("*.npz"))
    opts = parse_kv(a.ipopt)
    print("| gait | its iterations | polish iterations | COT before -> after | of the motion before -> after "
          "| verified |\n|---|---|---|---|---|---|", flush=True)
    for f in files:
        g = GaitResult.load(f)
        if g.mult_g is None:
            print(f"| {f.name} | {g.iterations} | (saved without multipliers: skipped) | | | |", flush=True)
            continue
        h = solve_gait(g.terrain, initial_guess=g, nodes=g.nodes, ipopt_options=opts or None, **g.settings)
        ok = bool(h.success and verify(h).ok)
        print(f"| {f.name} | {g.iterations} | {h.iterations} ({h.status}) | {g.cot:.5f} -> {h.cot:.5f} | "
              f"{g.cot_motion:.5f} -> {h.cot_motion:.5f} | {ok} |", flush=True)


if __name__ == "__main__":
    main()
