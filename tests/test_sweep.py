"""Multi-start sweeps: seeds, resumable store, executors (process pool, Dask), faults, histograms."""
import math
import os
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from amber_opt import Flat, GaitResult, Ramp, sweep
from amber_opt.machine import machine_id
from amber_opt.result import read_meta
import faults
from amber_opt.sweep import RECORD_FIELDS, StoreMismatch, run_seed, solve_run

pytestmark = pytest.mark.slow

TINY = (5, 5, 5, 3)
# with 200 iterations runs 0 and 3 converge (151 and 154 iterations, measured), runs 1, 2, 4
# stop at the limit (they need 227-325); either way a deterministic record, 2-3 s a run.
# These are tests of the sweep's machinery (store, resume, executors), so they solve the paper's NLP
# at the nodes only (the cost's quadrature on the nodes, Eq. 4 at the nodes), without the hip-speed
# margin and the toe-roll cap: at these nodes the default NLP converges in none of runs 0-5 within
# 200 iterations (measured).
FAST = dict(nodes=TINY, ipopt_options={"max_iter": 200}, progress=False, hip_speed_min=None, toe_roll_max=None,
            power_subintervals=2, dynamics_between_nodes=None)


def _key(rec):
    return (rec["index"], rec["seed"], rec["success"], rec["status"], rec["iterations"],
            None if math.isnan(rec["cot"]) else round(rec["cot"], 12))


def test_run_seeds_are_seedsequence_draws():
    assert run_seed(0, 3) == int(np.random.SeedSequence([0, 3]).generate_state(1)[0])
    assert len({run_seed(0, i) for i in range(100)}) == 100
    assert run_seed(0, 1) != run_seed(1, 0)


def test_resume_solves_only_missing_runs(tmp_path):
    store = tmp_path / "flat"
    a = sweep(Flat(), n=4, seed=0, store=store, workers=2, **FAST)
    assert a.solved_now == 4 and a.n == 4
    assert sorted(p.name for p in store.glob("run_*.npz")) == [f"run_{i:06d}.npz" for i in range(4)]
    assert not list(store.glob("*.part*")), "temporary files left behind"
    os.remove(store / "run_000002.npz")
    b = sweep(Flat(), n=4, seed=0, store=store, workers=2, **FAST)
    assert b.solved_now == 1
    assert [_key(r) for r in a.records] == [_key(r) for r in b.records]
    c = sweep(Flat(), n=4, seed=0, store=store, workers=2, **FAST)
    assert c.solved_now == 0 and [_key(r) for r in c.records] == [_key(r) for r in a.records]
    # n may grow: only the new runs are solved
    d = sweep(Flat(), n=5, seed=0, store=store, workers=2, **FAST)
    assert d.solved_now == 1 and d.n == 5
    # records hold the public fields; counts add up
    for r in d.table():
        for k in ("seed", "success", "status", "cot", "solve_time", "iterations", "dt", "step_time", "speed"):
            assert k in r
        assert set(r) == set(RECORD_FIELDS)
        assert r["machine"] == machine_id()                    # where it was solved (the path depends on it)
        assert (r["verified"] is None) == (not r["success"])   # converged runs are verified, others not
    assert sum(d.counts().values()) == 5
    # each run file holds its parameters; converged ones load as a GaitResult
    for rec in d.records:
        path = store / f"run_{rec['index']:06d}.npz"
        with np.load(path) as z:
            meta = read_meta(z)
            assert meta["sweep_params"]["terrain"] == "Flat()" and meta["sweep_params"]["nodes"] == list(TINY)
            assert ("q" in z.files) == rec["success"] == meta["sweep_record"]["success"]
        if rec["success"]:
            g = GaitResult.load(path)
            assert g.seed == rec["seed"] == run_seed(0, rec["index"]) and g.terrain == Flat()
        else:
            with pytest.raises(ValueError, match="no trajectories"):
                GaitResult.load(path)
    best = d.best()
    assert d.converged, "FAST runs of seeds 0-4 are expected to converge in part"
    assert isinstance(best, GaitResult) and best.cot == pytest.approx(min(d.cots))


def test_same_results_with_one_and_two_workers(tmp_path):
    one = sweep(Flat(), n=3, seed=7, store=tmp_path / "w1", workers=1, **FAST)
    two = sweep(Flat(), n=3, seed=7, store=tmp_path / "w2", workers=2, **FAST)
    assert [_key(r) for r in one.records] == [_key(r) for r in two.records]
    # and with any concurrent.futures executor, in memory
    mem = sweep(Flat(), n=3, seed=7, store=None, executor=ThreadPoolExecutor(1), **FAST)
    assert [_key(r) for r in mem.records] == [_key(r) for r in one.records]


def test_store_with_other_parameters_is_refused(tmp_path):
    store = tmp_path / "s"
    sweep(Flat(), n=1, seed=0, store=store, workers=1, **FAST)
    with pytest.raises(StoreMismatch, match="terrain"):
        sweep(Ramp(0.1), n=1, seed=0, store=store, workers=1, **FAST)
    with pytest.raises(StoreMismatch, match="seed"):
        sweep(Flat(), n=1, seed=1, store=store, workers=1, **FAST)
    with pytest.raises(StoreMismatch, match=r"nlp\.mu: stored 0\.6, asked 0\.8"):
        sweep(Flat(), n=1, seed=0, store=store, workers=1, mu=0.8, **FAST)
    # a setting given explicitly at its default is the same NLP: the store resumes
    assert sweep(Flat(), n=1, seed=0, store=store, workers=1, mu=0.6, **FAST).solved_now == 0
    # a store's identity is its NLP, not the package version that made it
    import json
    man = store / "sweep.json"
    meta = json.loads(man.read_text())
    meta["made_by"] = "0.0.1"
    man.write_text(json.dumps(meta))
    assert sweep(Flat(), n=1, seed=0, store=store, workers=1, **FAST).solved_now == 0
    # a setting added to the NLP since the store was made resumes it at its default, not otherwise
    del meta["nlp"]["speed"]
    man.write_text(json.dumps(meta))
    assert sweep(Flat(), n=1, seed=0, store=store, workers=1, **FAST).solved_now == 0
    with pytest.raises(StoreMismatch, match=r"nlp\.speed: stored None, asked 0\.5"):
        sweep(Flat(), n=1, seed=0, store=store, workers=1, speed=0.5, **FAST)
    meta["store_format"] = 0
    man.write_text(json.dumps(meta))
    with pytest.raises(StoreMismatch, match="store format 0"):
        sweep(Flat(), n=1, seed=0, store=store, workers=1, **FAST)


def test_summary_quotes_the_cot_of_the_motion_of_verified_runs():
    """A sweep's summary gives the COT of the motion over the verified runs only, beside the
    NLP's COT over the converged ones."""
    from amber_opt.experiments.sweep import SweepResult

    def rec(i, cot, motion, verified, success=True):
        return dict(index=i, seed=i, success=success, status="Solve_Succeeded" if success else "Maximum_Iterations_Exceeded",
                    cot=cot, cot_motion=motion, verified=verified, step_time=1.0, speed=0.8, dt=[0.1, 0.03, 0.02, 1e-5],
                    solve_time=60.0)
    r = SweepResult(Flat(), {}, [rec(0, 0.08, 0.081, True), rec(1, 0.05, 0.30, False), rec(2, 0.09, 0.092, True),
                                 rec(3, 0.07, 0.072, True), rec(4, float("nan"), None, None, success=False)])
    text = r.summary()
    assert "4/5 converged" in text and "COT min 0.0500" in text
    assert "COT of the motion (verified runs): min 0.0720 / median 0.0810 / max 0.0920" in text
    assert "verified: 3/4" in text
    # a store written before the COT of the motion was recorded: no such line, no error
    old = SweepResult(Flat(), {}, [dict(rec(0, 0.08, None, True))])
    assert "of the motion" not in old.summary()


def test_a_setting_added_since_a_record_reads_as_the_value_it_was_solved_at(monkeypatch):
    """fill_added_defaults: a record lacking a setting matches a request at the value the record
    was solved at (the default, or SOLVED_BEFORE_ADDED's entry when the default moved), not at
    another value."""
    from amber_opt.nlp import settings as S
    cur = S.Settings().as_dict()
    rec = {k: v for k, v in cur.items() if k not in ("speed", "restarts_at_cap")}
    assert S.fill_added_defaults(dict(rec), cur) == cur            # both at the values solved before
    assert "speed" not in S.fill_added_defaults(dict(rec), dict(cur, speed=0.5))
    assert "restarts_at_cap" not in S.fill_added_defaults(dict(rec), dict(cur, restarts_at_cap=1))
    # a default moved (here: restarts_at_cap to 1): a record without it was solved at 0, so a
    # request at the new default differs and one at 0 is the same solve
    import dataclasses

    @dataclasses.dataclass
    class Moved(S.Settings):
        restarts_at_cap: int = 1
    monkeypatch.setattr(S, "Settings", Moved)
    assert S.Settings().restarts_at_cap == 1
    assert "restarts_at_cap" not in S.fill_added_defaults(dict(rec), dict(cur, restarts_at_cap=1))
    assert S.fill_added_defaults(dict(rec), dict(cur, restarts_at_cap=0))["restarts_at_cap"] == 0


@pytest.mark.parametrize("kw,field", [(dict(n=0), "n"), (dict(seed=-1), "seed"), (dict(mu=-1), "mu"),
                                      (dict(nodes=(4, 5, 5, 3)), "nodes"), (dict(max_wall_time=0), "max_wall_time"),
                                      (dict(executor="pool"), "executor"), (dict(workers=0), "workers"),
                                      (dict(ipopt_options={"max_iter": -5}), "max_iter")])
def test_bad_arguments_name_the_field(tmp_path, kw, field):
    args = dict(n=1, store=tmp_path / "x", progress=False)
    args.update(kw)
    with pytest.raises((ValueError, TypeError), match=field):
        sweep(Flat(), **args)


def test_a_run_that_raises_is_recorded_and_the_sweep_goes_on(tmp_path):
    # a Python error inside run 1 (a run function that fails on purpose) is recorded with its
    # traceback; runs 0 and 2 are solved and stored as usual
    with ThreadPoolExecutor(2) as ex:
        r = sweep(Flat(), n=3, seed=0, store=tmp_path / "s", executor=ex, run=faults.raise_on_1, **FAST)
    recs = {rec["index"]: rec for rec in r.records}
    assert recs[1]["status"] == "Python_Exception" and "fault injected" in recs[1]["error"]
    assert all(recs[i]["status"] != "Python_Exception" and recs[i]["iterations"] > 0 for i in (0, 2))
    assert len(list((tmp_path / "s").glob("run_*.npz"))) == 3
    # the worker entry point itself: a bad guess kind is an error, not an exception
    params = dict(terrain="Flat()", seed=0, nodes=list(TINY), guess="no-such-guess", settings={}, ipopt_options={})
    i, g, err = solve_run(params, 0)
    assert g is None and "guess" in err


def test_worker_crash_is_recorded(tmp_path):
    """A run that kills its worker process is recorded as Worker_Crashed; others finish."""
    r = sweep(Flat(), n=3, seed=0, store=tmp_path / "c", workers=2, run=faults.crash_on_1, **FAST)
    st = {rec["index"]: rec["status"] for rec in r.records}
    assert st[1] == "Worker_Crashed" and "died" in r.records[1]["error"]
    assert st[0] != "Worker_Crashed" and st[2] != "Worker_Crashed"


def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster, distributed.Client(cluster) as client:
        r = sweep(Flat(), n=2, seed=7, store=tmp_path / "dask", executor=client.get_executor(), **FAST)
    local = sweep(Flat(), n=2, seed=7, store=tmp_path / "local", workers=1, **FAST)
    assert [_key(a) for a in r.records] == [_key(b) for b in local.records]


def test_histogram_writes_png(tmp_path):
    pytest.importorskip("matplotlib")
    from amber_opt import plots
    r = sweep(Flat(), n=3, seed=0, store=tmp_path / "h", workers=2, **FAST)
    out = tmp_path / "hist.png"
    fig = plots.cot_histogram({"flat": r}, out=out)
    assert out.exists() and out.stat().st_size > 1000
    assert fig.axes and "converged" in fig.axes[0].get_title()


def test_interrupted_runs_are_not_stored(tmp_path):
    """A run that comes back Interrupted (Ctrl-C reached its worker) is not a result: it is not
    written, the sweep says how to resume, and the next call solves it."""
    store = tmp_path / "int"
    with pytest.raises(KeyboardInterrupt, match="resume"):
        sweep(Flat(), n=3, seed=0, store=store, executor=ThreadPoolExecutor(1), run=faults.interrupted_1, **FAST)
    assert sorted(p.name for p in store.glob("run_*.npz")) == ["run_000000.npz", "run_000002.npz"]
    r = sweep(Flat(), n=3, seed=0, store=store, executor=ThreadPoolExecutor(1), **FAST)
    assert r.solved_now == 1 and r.n == 3


def _children(pid):
    """PIDs whose parent is ``pid`` (Linux /proc)."""
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as fh:
                    if int(fh.read().rsplit(")", 1)[1].split()[1]) == pid:
                        out.append(int(d))
            except (OSError, IndexError, ValueError):
                pass
    return out


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc")
def test_workers_exit_when_the_sweep_is_killed_hard(tmp_path):
    """kill -9 of the parent: its pool workers notice and exit (they used to wait forever)."""
    import signal
    import subprocess
    import sys
    import time
    p = subprocess.Popen([sys.executable, "-m", "amber_opt.cli", "sweep", "--terrain", "flat", "--n", "8",
                          "--store", str(tmp_path / "runs"), "--nodes", "5,5,5,3", "--ipopt", "max_iter=400",
                          "--workers", "2", "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 60
        kids = []
        while time.time() < deadline and len(kids) < 2:
            time.sleep(0.2)
            kids = _children(p.pid)
        assert len(kids) >= 2, "the sweep never started its workers"
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        deadline = time.time() + 15
        alive = kids
        while time.time() < deadline and alive:
            time.sleep(0.5)
            alive = [k for k in alive if os.path.exists(f"/proc/{k}") and
                     open(f"/proc/{k}/stat").read().rsplit(")", 1)[1].split()[0] != "Z"]
        assert not alive, f"workers {alive} outlived their parent"
    finally:
        if p.poll() is None:
            p.kill()


def test_store_without_trajectories_is_small_and_says_so(tmp_path):
    with ThreadPoolExecutor(2) as ex:
        r = sweep(Flat(), n=4, seed=0, store=tmp_path / "s", executor=ex, keep_trajectories=False, **FAST)
    assert r.converged and all(rec["verified"] in (True, False) for rec in r.converged)
    for p in (tmp_path / "s").glob("run_*.npz"):
        with np.load(p) as z:
            assert "q" not in z.files
        assert p.stat().st_size < 20_000
    with pytest.raises(ValueError, match="no trajectories"):
        r.best()
    assert len(r.verified) <= len(r.converged)


def test_a_sweep_of_another_robot_records_it(tmp_path):
    """sweep(robot=load_amber3(30)): the workers rebuild that robot; the store records it and a sweep of
    the default robot on that store is refused."""
    from amber_opt.model import load_amber3
    with ThreadPoolExecutor(1) as ex:
        r = sweep(Flat(), n=1, seed=0, store=tmp_path / "s", executor=ex, robot=load_amber3(30.0), **FAST)
    assert r.params["robot"] == {"loader": "amber3", "total_mass": 30.0}
    g = GaitResult.load(tmp_path / "s" / "run_000000.npz") if r.records[0]["success"] else None
    if g is not None:
        assert g.total_mass == pytest.approx(30.0)
    with pytest.raises(StoreMismatch):
        sweep(Flat(), n=1, seed=0, store=tmp_path / "s", workers=1, **FAST)


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    """A sweep of 4 runs, each converged one walked 2 steps in MuJoCo (shared by two tests)."""
    pytest.importorskip("mujoco")
    return sweep(Flat(), n=4, seed=0, store=tmp_path_factory.mktemp("sim") / "w", workers=2, simulate=2, **FAST)


def test_sweep_simulate_records_walking(simulated):
    """simulate=N: every converged run is walked in MuJoCo in its worker and its record says how
    far; runs that did not converge are not simulated; best(walking=True) picks among walkers;
    a sweep without simulate refuses best(walking=True)."""
    from amber_opt.sim.diagnose import CAUSES
    r = simulated
    assert r.params["simulate"] == 2
    for rec in r.records:
        if rec["success"]:
            assert isinstance(rec["walks"], bool) and 0 <= rec["sim_steps"] <= 2
            assert rec["walks"] == (rec["sim_steps"] >= 2 and rec["sim_reason"] == "")
            assert 0.0 <= rec["sim_saturation"] <= 1.0
            # why a faller fell (the first anomaly, amber_opt.sim.diagnose); "" for a walker
            fell = bool(rec["sim_reason"]) and "time limit" not in rec["sim_reason"]
            assert (rec["sim_cause"] in CAUSES and rec["sim_cause_detail"]) if fell else rec["sim_cause"] == ""
        else:
            assert rec["walks"] is None and rec["sim_steps"] is None
    w = r.best(walking=True)
    if r.walking:
        assert w is not None and w.cot == pytest.approx(min(x["cot"] for x in r.walking))
    else:
        assert w is None
    assert "walked 2 steps in MuJoCo" in r.summary()
    plain = sweep(Flat(), n=1, seed=0, store=None, workers=1, **FAST)
    with pytest.raises(ValueError, match="walking"):
        plain.best(walking=True)
    with pytest.raises(ValueError, match="simulate"):
        sweep(Flat(), n=1, store=None, simulate=-1, **FAST)


def test_histogram_of_a_simulated_sweep(simulated, tmp_path):
    """Fig. 6 of a sweep made with simulate=N draws the runs that walked on top."""
    from amber_opt.plots import cot_histogram
    r = simulated
    fig = cot_histogram({"flat": r}, out=tmp_path / "h.png")
    assert (tmp_path / "h.png").stat().st_size > 5000
    ax = fig.axes[0]
    assert any("walked 2 steps" in t.get_text() for t in ax.get_legend().get_texts())
    assert len(ax.patches) == 2 * 25          # the converged bins and the walked bins


def test_table2_row_without_a_gait_says_why():
    """format_table2: a terrain whose pool is empty says whether none converged, verified or walked,
    and keeps its real counts."""
    from amber_opt.study import format_table2
    base = dict(terrain="stairs:0.08,0.5", runs=4, paper_cot=0.357, paper_step_time=1.16, cot_min=None)
    rows = [dict(base, converged=2, verified=1, walked=0), dict(base, converged=2, verified=0, walked=0),
            dict(base, converged=0, verified=0, walked=0)]
    text = format_table2(dict(simulate=20, rows=rows, trends=[]))
    lines = [ln for ln in text.splitlines() if ln.startswith("stairs")]
    assert "none walked" in lines[0] and "| 2/4 | 1 | 0" in lines[0]
    assert "none verified" in lines[1] and "| 2/4 | 0 | 0" in lines[1]
    assert "none converged" in lines[2] and "| 0/4 | 0 | 0" in lines[2]
    plain = format_table2(dict(simulate=0, rows=[dict(base, converged=3, verified=0, walked=None)], trends=[]))
    assert "none verified" in plain and "| 3/4 | 0" in plain and "walked" not in plain


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc")
def test_ctrl_c_stops_a_sweep_at_once_and_keeps_finished_runs(tmp_path):
    """SIGINT (Ctrl-C) during amber-opt sweep: one line on stderr, exit 130 within 5 s, its workers
    gone, and every run that had finished is in the store (a second call resumes)."""
    import signal
    import subprocess
    import sys
    import time
    store = tmp_path / "runs"
    args = [sys.executable, "-m", "amber_opt.cli", "sweep", "--terrain", "flat", "--n", "12", "--store", str(store),
            "--nodes", "5,5,5,3", "--ipopt", "max_iter=200", "--set", "power_subintervals=2",
            "dynamics_between_nodes=None", "hip_speed_min=None", "toe_roll_max=None", "--workers", "2", "--quiet"]
    # a shell without job control starts background commands with SIGINT ignored, and Python then
    # installs no KeyboardInterrupt handler: give the child the terminal's default, as Ctrl-C finds it
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not list(store.glob("run_*.npz")) and p.poll() is None:
            time.sleep(0.2)
        assert p.poll() is None, ("the sweep ended before any run finished", p.communicate())
        kids = _children(p.pid)
        assert list(store.glob("run_*.npz")), "no run finished in 120 s"
        t0 = time.time()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
        took = time.time() - t0
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130 and took < 5.0, (p.returncode, took, err)
    assert len(err.strip().splitlines()) == 1 and "interrupted" in err, err
    time.sleep(1.0)
    assert not [k for k in kids if os.path.exists(f"/proc/{k}") and
                open(f"/proc/{k}/stat").read().rsplit(")", 1)[1].split()[0] != "Z"]
    kept = sorted(store.glob("run_*.npz"))
    for f in kept:
        with np.load(f) as z:
            assert read_meta(z)["sweep_record"]["index"] == int(f.stem.split("_")[1])


def test_study200_resume_passes_over_chunks_a_later_chunk_followed(tmp_path, monkeypatch):
    """benchmarks/study200.py resumed: a terrain's chunk whose successor has begun in the store is
    not summarised or re-ranked again (it once rewrote the summary to the chunk's runs and solved
    the chunk's stale best gait again); the chunk in progress is swept."""
    import importlib.util
    import types
    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("study200_under_test", root / "benchmarks" / "study200.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    store = tmp_path / "store" / "flat"
    store.mkdir(parents=True)
    (store / "run_000010.npz").write_bytes(b"")  # chunk 2 (runs 10-19) has begun
    calls, ranked = [], []

    def fake_sweep(terrain, n, **kw):
        calls.append(n)
        return types.SimpleNamespace(records=[dict(index=i, cot=1.0) for i in range(n)], solved_now=0,
                                     converged=[], verified=[], walking=[])
    monkeypatch.setattr(sys.modules["amber_opt.sweep"], "sweep", fake_sweep)
    monkeypatch.setattr(mod, "save_best", lambda name, terrain, r, k: ranked.append(len(r.records)))
    mod.main(["--n", "30", "--chunk", "10", "--terrains", "flat", "--out", str(tmp_path)])
    assert calls == [20, 30] and ranked == [20, 30]
    assert len((tmp_path / "flat.jsonl").read_text().splitlines()) == 30
