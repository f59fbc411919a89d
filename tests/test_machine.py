"""The machine facts a solve records, and the thread counts it fixes: one seed, one path,
from the API, a sweep worker and the CLI, whatever the environment says."""
import os
import subprocess
import sys

import numpy as np
import pytest

from amber_opt import Flat, GaitResult, solve_gait, sweep
from amber_opt.machine import SOLVE_THREADS, machine_id, solve_threads

NODES, SEED, ITERS = (9, 9, 9, 3), 5, 25


def test_machine_id_names_the_cpu_and_cores():
    m = machine_id()
    assert f"{os.cpu_count()} cores" in m and m.count(",") >= 3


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

    s = sweep(Flat(), n=1, seed=0, store=tmp_path / "sw", workers=1, nodes=NODES, progress=False,
              ipopt_options={"max_iter": ITERS})
    rec = s.records[0]
    from amber_opt.experiments.records import run_seed
    worker = solve_gait(Flat(), seed=run_seed(0, 0), nodes=NODES, ipopt_options={"max_iter": ITERS})
    assert (rec["iterations"], rec["max_violation"]) == (worker.iterations, worker.max_violation)
    assert set(rec["threads"].values()) == {SOLVE_THREADS}

    out = tmp_path / "cli.npz"
    env = dict(os.environ, OPENBLAS_NUM_THREADS="2", OMP_NUM_THREADS="2")
    r = subprocess.run([sys.executable, "-m", "amber_opt.cli", "solve", "--nodes", ",".join(map(str, NODES)),
                        "--seed", str(SEED), "--max-iter", str(ITERS), "--out", str(out)],
                       capture_output=True, text=True, env=env, timeout=300)
    assert out.exists(), r.stdout + r.stderr
    cli = GaitResult.load(out)
    assert cli.iterations == api.iterations and np.array_equal(cli.x, api.x)
    assert set(cli.stats["threads"].values()) == {SOLVE_THREADS}
