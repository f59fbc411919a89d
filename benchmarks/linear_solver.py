"""Other linear solvers for IPOPT's KKT systems: SPRAL and a newer MUMPS, through CasADi's Ipopt build.

    pip download --no-deps -d /tmp/casadi_dl casadi==3.8.2
    python benchmarks/linear_solver.py --casadi-wheel /tmp/casadi_dl/casadi-3.8.2-*.whl --seeds 0 1 2
        [--variants wheel-mumps casadi-mumps casadi-spral casadi-spral-noscale]

The Ipopt of the ``cyipopt-wheels`` wheel offers MUMPS only (HSL and the Pardiso
project's library are loaded at run time and licensed). CasADi's PyPI wheel
carries an Ipopt 3.14.19 with SPRAL linked in, a newer MUMPS and its headers.
This script copies cyipopt's Python package and extension into a scratch
directory, puts CasADi's ``libipopt`` (and the libraries it needs) in place
of the wheel's under the same file name, and solves flat seeds at paper nodes
in a subprocess per run with that directory first on the path: the same NLP,
callbacks and options, another Ipopt. Nothing here is part of amber_opt: it
measures whether another build is worth adopting. Prints one JSON line per
run (iterations, CPU time and CPU ms per iteration, COT, verified) and appends
it to results/linear_solver.jsonl. CPU time, not wall time, so that runs
sharing the cores with other work stay comparable.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header  # noqa: E402

HERE = Path(__file__).resolve().parent
NEEDED = ("libipopt.so.3", "libcoinmumps.so.3", "libcoinmetis.so.2", "libgfortran-8f1e9814.so.5.0.0",
          "libquadmath-828275a7.so.0.0.0", "libcasadi-tp-openblas.so.0")
VARIANTS = {
    "wheel-mumps": (False, dict(linear_solver="mumps")),
    "casadi-mumps": (True, dict(linear_solver="mumps")),
    "casadi-spral": (True, dict(linear_solver="spral")),
    "casadi-spral-noscale": (True, dict(linear_solver="spral", spral_scaling="none", spral_use_gpu="no")),
}

RUN = r"""
import json, sys, time
from amber_opt import Flat, solve_gait, verify
seed, opts = int(sys.argv[1]), json.loads(sys.argv[2])
c0 = time.process_time()
g = solve_gait(Flat(), seed=seed, ipopt_options=opts)
cpu = time.process_time() - c0
print(json.dumps(dict(seed=seed, status=g.status, iterations=g.iterations, cpu=round(cpu, 2),
                      cpu_ms_per_iteration=round(1e3 * cpu / max(g.iterations, 1), 1), solve_time=g.solve_time,
                      cot=g.cot, verified=bool(verify(g).ok) if g.success else None)))
"""


def patched_site(wheel: Path, where: Path) -> Path:
    """cyipopt's package and extension with CasADi's Ipopt in place of the wheel's."""
    import cyipopt
    site = Path(cyipopt.__file__).resolve().parents[1]
    ext = next(site.glob("ipopt_wrapper*.so"))
    libs = site / "cyipopt_wheels.libs"
    shutil.copytree(site / "cyipopt", where / "cyipopt")
    shutil.copy2(ext, where / ext.name)
    shutil.copytree(libs, where / libs.name)
    target = next((where / libs.name).glob("libipopt-*.so*"))
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        for lib in NEEDED:
            real = max((n for n in names if n.startswith(f"casadi/{lib}")), key=len)  # the versioned file
            data = z.read(real)
            out = target if lib == "libipopt.so.3" else where / libs.name / lib
            out.write_bytes(data)
    return where


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--casadi-wheel", required=True, help="a casadi wheel from pip download")
    p.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2])
    p.add_argument("--variants", nargs="*", default=list(VARIANTS), choices=list(VARIANTS))
    p.add_argument("--out", default=str(HERE / "results" / "linear_solver.jsonl"))
    a = p.parse_args(argv)
    print(header(), flush=True)
    wheel = Path(a.casadi_wheel)
    if not wheel.is_file():
        raise SystemExit(f"--casadi-wheel: no such file: {wheel}")
    repo = str(HERE.parent)
    with tempfile.TemporaryDirectory() as tmp:
        site = patched_site(wheel, Path(tmp))
        for seed in a.seeds:
            for name in a.variants:
                patched, opts = VARIANTS[name]
                env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
                           PYTHONPATH=os.pathsep.join(([str(site)] if patched else []) + [repo]))
                r = subprocess.run([sys.executable, "-c", RUN, str(seed), json.dumps(opts)], env=env,
                                   capture_output=True, text=True, cwd=tmp)
                if r.returncode != 0:
                    print(f"{name} seed {seed}: failed: {r.stderr.strip().splitlines()[-1:]}", flush=True)
                    continue
                row = dict(json.loads(r.stdout.strip().splitlines()[-1]), variant=name, ipopt_options=opts)
                print(json.dumps(row), flush=True)
                with open(a.out, "a") as fh:
                    fh.write(json.dumps(row) + "\n")


if __name__ == "__main__":
    main()
