"""The machine facts a solve records, and the thread counts it fixes: one seed, one path,
from the API, a sweep worker and the CLI, whatever the environment says."""
import json
import os
import platform
import subprocess
import sys

import numpy as np
import pytest

from amber_opt import Flat, GaitResult, solve_gait, sweep
from amber_opt.machine import (BLAS_CORETYPE, PIN_VARIABLE, SOLVE_THREADS, _cpu, machine_id, pin_blas_kernels,
                               solve_threads)

NODES, SEED, ITERS = (9, 9, 9, 3), 5, 25


def test_machine_id_names_the_cpu_and_cores():
    m = machine_id()
    assert f"{os.cpu_count()} cores" in m and m.count(",") >= 3


AVX2 = platform.machine().lower() in ("x86_64", "amd64") and {"avx2", "fma"} <= _cpu()[1]


def test_pin_blas_kernels_keeps_the_users_choice_and_auto(monkeypatch):
    monkeypatch.setenv("OPENBLAS_CORETYPE", "Sandybridge")
    assert pin_blas_kernels() == "Sandybridge" and os.environ["OPENBLAS_CORETYPE"] == "Sandybridge"
    monkeypatch.delenv("OPENBLAS_CORETYPE")
    monkeypatch.setenv(PIN_VARIABLE, "auto")
    assert pin_blas_kernels() is None and "OPENBLAS_CORETYPE" not in os.environ
    monkeypatch.setenv(PIN_VARIABLE, "Sandybridge")
    assert pin_blas_kernels() == "Sandybridge" and os.environ["OPENBLAS_CORETYPE"] == "Sandybridge"
    monkeypatch.delenv("OPENBLAS_CORETYPE")
    monkeypatch.delenv(PIN_VARIABLE)
    assert pin_blas_kernels() == (BLAS_CORETYPE if AVX2 else None)
    assert os.environ.get("OPENBLAS_CORETYPE") == (BLAS_CORETYPE if AVX2 else None)
    machine_id.cache_clear()
    assert ("OPENBLAS_CORETYPE=" in machine_id()) == AVX2


def _kernels_in_a_fresh_process(env):
    code = ("import amber_opt, cyipopt, numpy, scipy.linalg, json; from amber_opt.machine import blas_kernels; "
            "print(json.dumps(blas_kernels()))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not AVX2, reason="the pin applies to x86-64 CPUs with AVX2 and FMA")
def test_importing_amber_opt_pins_every_openblas_it_loads():
    """In a process where nobody set OPENBLAS_CORETYPE, numpy's, scipy's and MUMPS's OpenBLAS
    (loaded after ``import amber_opt``) all compute with BLAS_CORETYPE's kernels; a user's
    choice wins."""
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", PIN_VARIABLE)}
    kernels = _kernels_in_a_fresh_process(env)
    assert len(kernels) >= 2 and set(kernels.values()) == {BLAS_CORETYPE}, kernels
    kernels = _kernels_in_a_fresh_process(dict(env, OPENBLAS_CORETYPE="Sandybridge"))
    assert set(kernels.values()) == {"Sandybridge"}, kernels


def test_solve_threads_limits_and_restores():
    from threadpoolctl import threadpool_info
    import numpy  # noqa: F401  (its OpenBLAS is loaded)
    before = {i["filepath"]: i["num_threads"] for i in threadpool_info()}
    with solve_threads(1) as rec:
        assert rec and set(rec.values()) == {1}
        assert all(i["num_threads"] == 1 for i in threadpool_info())
    assert {i["filepath"]: i["num_threads"] for i in threadpool_info()} == before


@pytest.mark.slow
def test_a_seed_takes_one_path_from_the_api_a_sweep_worker_and_the_cli(tmp_path):
    """The same capped solve, three ways, the CLI under OPENBLAS_NUM_THREADS=2 and
    OMP_NUM_THREADS=2: the same final iterate (to the last bit; the sweep's record by its
    constraint violation), and every library at SOLVE_THREADS during the solve."""
    api = solve_gait(Flat(), seed=SEED, nodes=NODES, ipopt_options={"max_iter": ITERS})
    assert set(api.stats["threads"].values()) == {SOLVE_THREADS}
    assert api.stats["blas_kernels"] and all(api.stats["blas_kernels"].values())

    s = sweep(Flat(), n=1, seed=0, store=tmp_path / "sw", workers=1, nodes=NODES, progress=False,
              ipopt_options={"max_iter": ITERS})
    rec = s.records[0]
    from amber_opt.experiments.records import run_seed
    worker = solve_gait(Flat(), seed=run_seed(0, 0), nodes=NODES, ipopt_options={"max_iter": ITERS})
    assert (rec["iterations"], rec["max_violation"]) == (worker.iterations, worker.max_violation)
    assert set(rec["threads"].values()) == {SOLVE_THREADS}
    assert rec["blas_kernels"] == api.stats["blas_kernels"]

    out = tmp_path / "cli.npz"
    env = dict(os.environ, OPENBLAS_NUM_THREADS="2", OMP_NUM_THREADS="2")
    r = subprocess.run([sys.executable, "-m", "amber_opt.cli", "solve", "--nodes", ",".join(map(str, NODES)),
                        "--seed", str(SEED), "--max-iter", str(ITERS), "--out", str(out)],
                       capture_output=True, text=True, env=env, timeout=300)
    assert out.exists(), r.stdout + r.stderr
    cli = GaitResult.load(out)
    assert cli.iterations == api.iterations and np.array_equal(cli.x, api.x)
    assert set(cli.stats["threads"].values()) == {SOLVE_THREADS}
