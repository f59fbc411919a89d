"""Where a solve's CPU goes, down to the native libraries: MUMPS's factorisations and back-solves,
IPOPT's own work, the NLP callbacks, sampled with py-spy.

    python benchmarks/native_profile.py [--seed 1] [--terrain flat] [--rate 50] [--keep spy.txt]

One solve (``solve_gait(terrain, seed=SEED)``, the defaults) runs in a child process under
``py-spy record --native`` (``pip install py-spy``; it needs ptrace, which root has). Every sample
is a whole stack, Python and native frames together, so a sample counts where it sits: in MUMPS's
solve phase (``dmumps_sol*``), its factorisation (``dmumps_fac*``), the Jacobian or constraint
callbacks, IPOPT's limited-memory update, or the rest of IPOPT. The shares hold under load (other
work on the cores slows every part alike); the time per iteration does not. OpenBLAS's internal
symbols are stripped, so the names of the leaf functions in it are approximate.
"""
from __future__ import annotations

import argparse
import collections
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header  # noqa: E402

#: (category, test on the whole stack), first match wins
CATEGORIES = (
    ("MUMPS back-solves", lambda s: "dmumps_sol" in s),
    ("MUMPS factorisation", lambda s: "dmumps_fac" in s),
    ("MUMPS analysis", lambda s: "dmumps_ana" in s),
    ("MUMPS other", lambda s: "mumps" in s.lower()),
    ("Jacobian callback", lambda s: "eval_jac_g" in s),
    ("constraint callback", lambda s: "eval_g" in s),
    ("objective and gradient callbacks", lambda s: "eval_f" in s or "eval_grad_f" in s),
    ("IPOPT L-BFGS update", lambda s: "LimMemQuasiNewton" in s or "LowRank" in s),
    ("IPOPT other", lambda s: "Ipopt" in s),
    ("Python and the rest (imports, setup, verify)", lambda s: True),
)


def classify(raw: str, top: int = 15):
    """(total samples, {category: samples}, [(leaf, samples)]) from py-spy's raw (collapsed) output."""
    cats, leaves, total = collections.Counter(), collections.Counter(), 0
    for line in raw.splitlines():
        stack, _, n = line.rstrip().rpartition(" ")
        if not stack or not n.isdigit():
            continue
        n = int(n)
        total += n
        cats[next(name for name, test in CATEGORIES if test(stack))] += n
        leaf = stack.split(";")[-1]
        m = re.match(r"(.*?) \((.*)\)$", leaf)
        leaves[f"{m.group(1)} ({Path(m.group(2).split(':')[0]).name})" if m else leaf] += n
    return total, cats, leaves.most_common(top)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--terrain", default="flat")
    p.add_argument("--rate", type=int, default=50, help="samples per second")
    p.add_argument("--keep", default=None, help="also write py-spy's raw samples to this file")
    a = p.parse_args(argv)
    beside = Path(sys.executable).parent / "py-spy"   # a venv's, when its bin is not on PATH
    spy = shutil.which("py-spy") or (str(beside) if beside.exists() else None)
    if spy is None:
        sys.exit("native_profile: py-spy is not installed (pip install py-spy)")
    print(header(), flush=True)
    code = ("from amber_opt import solve_gait; from amber_opt.terrain import parse_terrain; "
            f"g = solve_gait(parse_terrain({a.terrain!r}), seed={a.seed}); "
            "print(f'solve: {g.status}, {g.iterations} iterations, {g.solve_time:.1f} s')")
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "spy.txt"
        r = subprocess.run([spy, "record", "--native", "--rate", str(a.rate), "--format", "raw", "-o", str(out),
                            "--", sys.executable, "-c", code], capture_output=True, text=True)
        print("\n".join(line for line in r.stdout.splitlines() if line.startswith("solve:")))
        if not out.exists():
            sys.exit(f"native_profile: py-spy wrote no samples:\n{r.stderr.strip()}")
        raw = out.read_text()
        if a.keep:
            Path(a.keep).write_text(raw)
    total, cats, leaves = classify(raw)
    print(f"\n{total} samples at {a.rate} per second\n\n| where | share |\n|---|---|")
    for name, _ in CATEGORIES:
        if cats[name]:
            print(f"| {name} | {100 * cats[name] / total:.1f} % |")
    print("\nleaf functions (the innermost frame of each sample):")
    for leaf, n in leaves:
        print(f"  {100 * n / total:5.1f} %  {leaf}")


if __name__ == "__main__":
    main()
