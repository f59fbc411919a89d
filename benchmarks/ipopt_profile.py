"""Where a solve's iterations and time go, inside IPOPT: per seed, its iterations, restoration
iterations, MUMPS factorisations and back-solves per iteration, CPU per iteration, and IPOPT's own
timing split (``print_timing_statistics``).

    python benchmarks/ipopt_profile.py [--seeds 0 1 2] [--ipopt key=value ...] [--max-iter N]

Seeds are flat ground at paper nodes, solved one after the other in this process, each with and
without ``--ipopt``'s options when ``--compare`` is given (pairs solved back to back share the
machine's load alike, so their CPU per iteration compares). IPOPT writes its log to a temporary
file read back here (nothing reaches stdout). CPU is this process's CPU time, which drifts less
than wall time when other work shares the cores.
"""
from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, parse_kv  # noqa: E402

TIMERS = ("OverallAlgorithm", "LinearSystemBackSolve", "Function Evaluations")


def profile(seed: int, opts: dict, max_iter: int | None) -> str:
    from amber_opt import Flat, solve_gait, verify
    with tempfile.TemporaryDirectory() as d:
        log = Path(d) / "ipopt.txt"
        o = dict(opts, output_file=str(log), file_print_level=8, print_timing_statistics="yes")
        if max_iter is not None:
            o["max_iter"] = max_iter
        c0 = time.process_time()
        g = solve_gait(Flat(), seed=seed, ipopt_options=o)
        cpu = time.process_time() - c0
        txt = log.read_text()
    it = max(g.iterations, 1)
    fac, solves = txt.count("Calling MUMPS-2"), txt.count("Calling MUMPS-3")
    split = {k: float(m.group(1)) for k in TIMERS
             if (m := re.search(re.escape(k) + r"\.*:\s+([\d.]+)", txt))}
    motion = f"{g.cot_variants['motion']:.4f}" if g.success else "-"
    ok = verify(g).ok if g.success else None
    return (f"seed {seed:3d} {str(opts):<40} {g.status:<28} it {g.iterations:5d} (restoration "
            f"{g.stats.get('restoration_iterations')}), factorisations {fac}, back-solves {solves / it:.1f}/it, "
            f"CPU {cpu:.1f} s = {1e3 * cpu / it:.0f} ms/it; IPOPT {split.get('OverallAlgorithm', 0):.1f} s of which "
            f"MUMPS {split.get('LinearSystemBackSolve', 0):.1f} s, callbacks "
            f"{split.get('Function Evaluations', 0):.1f} s; COT of the motion {motion}, verified {ok}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, nargs="*", default=[0])
    p.add_argument("--ipopt", nargs="*", default=[], help="IPOPT options key=value over the defaults")
    p.add_argument("--compare", action="store_true", help="also solve each seed with the defaults, just before")
    p.add_argument("--max-iter", type=int, default=None)
    a = p.parse_args(argv)
    print(header(), flush=True)
    opts = parse_kv(a.ipopt)
    for s in a.seeds:
        for o in ([{}, opts] if a.compare else [opts]):
            print(profile(s, o, a.max_iter), flush=True)


if __name__ == "__main__":
    main()
