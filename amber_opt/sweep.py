"""Multi-start sweeps: one terrain solved from many seeded random guesses (Sec. V-C, Fig. 6).

``sweep(terrain, n=200, seed=0, store=DIR)`` solves runs ``i = 0 .. n-1``,
run ``i`` from the guess seed ``run_seed(seed, i)``, a 32-bit integer drawn by
``numpy.random.SeedSequence([seed, i])``: a run's result depends only on
(seed, i) and the parameters, never on which worker ran it or how many there
were.

Store layout (``DIR``)::

    sweep.json         the parameters every run shares (terrain repr, nodes,
                       NLP settings resolved for the terrain, IPOPT options over
                       the defaults, guess kind, store format; the package version
                       that made it is recorded but not compared)
    run_000012.npz     run 12: its parameters and result (GaitResult.save
                       format; trajectories kept for converged runs only,
                       and not at all with keep_trajectories=False)

Every converged run is checked by :func:`amber_opt.verify` in its worker; the
record says whether it passed (``verified``) and which checks failed.

Each run file is written atomically (temporary file, then ``os.replace``), in
the main process as each run finishes, so an interrupted sweep (Ctrl-C, a
killed worker or machine) loses no finished run and the next call with the
same arguments solves only what is missing. A store made with other
parameters is refused (:class:`StoreMismatch`), never mixed; ``n`` may grow.

Executors. Default: a local process pool with one worker per core (MUMPS is
not thread-safe and cyipopt problems do not pickle, so every worker builds its
own NLP and is shipped only the terrain, seed and settings). Any
``concurrent.futures.Executor`` works, e.g. Dask's
``distributed.Client(address).get_executor()``. A run whose worker dies is
retried alone once; if it kills its worker again it is recorded as failed
(status ``Worker_Crashed``) and the sweep goes on.
"""
from __future__ import annotations

import json
import math
import os
import time
import traceback
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .result import meta_array, read_meta
from .terrain import as_terrain, terrain_from_repr

#: the fields of every per-run record (public: SweepResult.table() rows)
RECORD_FIELDS = ("index", "seed", "success", "status", "cot", "solve_time", "iterations", "dt", "durations",
                 "step_time", "speed", "step_length", "max_violation", "verified", "verify_failed", "error",
                 "walks", "sim_steps", "sim_reason", "sim_saturation", "refined", "machine",
                 "sim_cause", "sim_cause_detail", "cot_motion", "residual", "energy_balance")

DEFAULT_WALL_TIME = 900.0  # s: above the slowest run's 1500 iterations, so the cap decides, not the CPU
#: the store's format (sweep.json and run files); a store of another format is refused
STORE_FORMAT = 1


class StoreMismatch(ValueError):
    """The store holds runs made with other parameters."""


def run_seed(seed: int, i: int) -> int:
    """Guess seed of run ``i`` of a sweep with base ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(i)]).generate_state(1)[0])


def _solve_run(params: dict, i: int):
    """Worker entry point: build the NLP here, solve run i, return (i, GaitResult or error)."""
    for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(k, "1")
    from .solve import solve_gait
    if os.environ.get("AMBER_OPT_TEST_CRASH_RUN") == str(i):  # fault injection for the test suite
        os._exit(3)
    try:
        if os.environ.get("AMBER_OPT_TEST_RAISE_RUN") == str(i):
            raise RuntimeError("fault injected by the test suite")
        robot = None
        if params.get("robot"):
            from .model import robot_from_spec
            robot = robot_from_spec(params["robot"])
        g = solve_gait(terrain_from_repr(params["terrain"]), seed=run_seed(params["seed"], i),
                       nodes=tuple(params["nodes"]), ipopt_options=dict(params["ipopt_options"]),
                       guess=params["guess"], robot=robot, **params["settings"])
        if g.success:  # every converged run is checked independently (verify), here in the worker
            from .verify import verify
            rep = verify(g)
            g.stats["verify"] = dict(ok=bool(rep.ok), failed=[c.name for c in rep.checks if not c.passed],
                                     values={c.name: float(c.value) for c in rep.checks})
            if params.get("simulate"):  # and walked in MuJoCo (the default controller, undisturbed)
                from .sim.validate import walk_test
                g.stats["walk"] = walk_test(g, steps=int(params["simulate"])).as_record()
        return i, g, None
    except Exception:  # recorded as a failed run, the sweep goes on
        return i, None, traceback.format_exc()


def _record(i: int, seed: int, g=None, error: str | None = None, status: str | None = None) -> dict:
    """One run's record (the fields of ``RECORD_FIELDS``). ``verified``: whether a
    converged run passed :func:`amber_opt.verify` (None if it did not converge),
    ``verify_failed`` the names of the checks it failed; ``walks``, ``sim_steps``,
    ``sim_reason``, ``sim_saturation``, ``sim_cause``, ``sim_cause_detail``: the closed-loop
    result of a sweep with ``simulate=N`` (None otherwise, and for runs that did not converge;
    the cause is :func:`amber_opt.sim.diagnose.fall_cause`'s);
    ``cot_motion``: Eq. 11 on the motion between the nodes (:mod:`amber_opt.motion`),
    ``residual`` its largest between-node dynamics residual (N m), ``energy_balance``
    its energy balance over the step relative to m g d or m g |dz| (converged runs; None otherwise);
    ``refined``: how many times between-node refinement solved the run again
    (``Settings.refine``; None when it was off); ``machine``: where the run was solved
    (:func:`amber_opt.machine.machine_id`; the solve's path depends on the CPU)."""
    walk = dict(walks=None, sim_steps=None, sim_reason=None, sim_saturation=None, sim_cause=None,
                sim_cause_detail=None)
    if g is None:
        return dict(index=i, seed=seed, success=False, status=status or "Python_Exception", cot=math.nan,
                    solve_time=math.nan, iterations=0, dt=[], durations=[], step_time=math.nan, speed=math.nan,
                    step_length=math.nan, max_violation=math.nan, verified=None, verify_failed=[], error=error,
                    refined=None, machine=None, cot_motion=math.nan, residual=math.nan, energy_balance=math.nan,
                    **walk)
    ver = g.stats.get("verify") if g.success else None
    w = g.stats.get("walk") if g.success else None
    if w is not None:
        walk = {k: w.get(k) for k in walk}
    return dict(index=i, seed=seed, success=bool(g.success), status=g.status, cot=float(g.cot),
                solve_time=float(g.solve_time), iterations=int(g.iterations), dt=[float(d) for d in g.dt],
                durations=[] if g.durations is None else [float(d) for d in g.durations],
                step_time=float(g.step_time), speed=float(g.speed), step_length=float(g.step_length),
                max_violation=float(g.max_violation), verified=None if ver is None else bool(ver["ok"]),
                verify_failed=[] if ver is None else list(ver["failed"]), error=g.error,
                refined=_refined(g), machine=g.stats.get("machine"), **_motion_fields(g), **walk)


def _motion_fields(g) -> dict:
    """cot_motion, residual, energy_balance of a run (NaN where not converged or not recorded)."""
    out = dict(cot_motion=math.nan, residual=math.nan, energy_balance=math.nan)
    if not g.success:
        return out
    out["cot_motion"] = float(g.stats.get("cot_variants", {}).get("motion", math.nan))
    vals = (g.stats.get("verify") or {}).get("values", {})
    out["residual"] = float(vals.get("between-node dynamics", math.nan))
    out["energy_balance"] = float(vals.get("energy balance (rel)", math.nan))
    return out


def _refined(g) -> int | None:
    """Refinement solves of a run (``GaitResult.stats["refine"]``), None without refinement."""
    log = g.stats.get("refine")
    return None if log is None else sum(bool(r["solved_again"]) for r in log)


@dataclass
class SweepResult:
    """The runs of one sweep (``records``: one dict per run, by index)."""

    terrain: object
    params: dict
    records: list
    store: Path | None = None
    wall_time: float = 0.0
    solved_now: int = 0
    extra: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.records)

    @property
    def converged(self) -> list:
        return [r for r in self.records if r["success"]]

    @property
    def verified(self) -> list:
        """Converged runs that passed :func:`amber_opt.verify`."""
        return [r for r in self.converged if r.get("verified")]

    @property
    def walking(self) -> list:
        """Converged runs that walked in the sweep's simulation (``simulate=N``)."""
        return [r for r in self.converged if r.get("walks")]

    @property
    def cots(self) -> np.ndarray:
        """COT of every converged run."""
        return np.array([r["cot"] for r in self.converged])

    def counts(self) -> dict:
        """Number of runs by IPOPT status."""
        out: dict = {}
        for r in self.records:
            out[r["status"]] = out.get(r["status"], 0) + 1
        return out

    def best(self, verified: bool = False, walking: bool = False):
        """The converged run with the lowest COT, as a GaitResult (None if none
        qualifies); ``verified=True``: among the runs that passed ``verify``;
        ``walking=True``: among those that walked in the sweep's simulation
        (a sweep made with ``simulate=N``; without it an error says so).
        A store written with ``keep_trajectories=False`` holds none: an error says so."""
        ok = self.verified if verified else self.converged
        if walking:
            if not self.params.get("simulate"):
                raise ValueError("walking: this sweep simulated no run (solve it with simulate=N, "
                                 "or amber-opt sweep --simulate N)")
            ok = [r for r in ok if r.get("walks")]
        if not ok:
            return None
        r = min(ok, key=lambda r: r["cot"])
        if self.store is None:
            return self.extra.get("gaits", {}).get(r["index"])
        from .result import GaitResult
        return GaitResult.load(_run_path(self.store, r["index"]))

    def table(self) -> list:
        """Rows (dicts), one per run."""
        return [dict(r) for r in self.records]

    def to_dataframe(self):
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - optional
            raise ImportError("to_dataframe needs pandas (pip install pandas); table() gives the same rows") from e
        return pd.DataFrame(self.table())

    def summary(self) -> str:
        ok = self.converged
        lines = [f"sweep of {self.terrain!r}: {len(ok)}/{self.n} converged "
                 f"({', '.join(f'{k} {v}' for k, v in sorted(self.counts().items()))})"]
        if ok:
            c = self.cots
            b = min(ok, key=lambda r: r["cot"])
            lines.append(f"COT min {c.min():.4f} / median {np.median(c):.4f} / max {c.max():.4f}; best run "
                         f"{b['index']} (seed {b['seed']}): step time {b['step_time']:.3f} s, speed {b['speed']:.3f} m/s, "
                         f"dt [{', '.join(f'{d:.3g}' for d in b['dt'])}]")
            ts = np.array([r["solve_time"] for r in ok])
            lines.append(f"solve time of converged runs: median {np.median(ts):.1f} s, max {ts.max():.1f} s")
            ver = sum(1 for r in ok if r.get("verified"))
            walk = ""
            if self.params.get("simulate"):
                w = self.walking
                walk = f"; walked {self.params['simulate']} steps in MuJoCo: {len(w)}/{len(ok)}"
                if w:
                    b = min(w, key=lambda r: r["cot"])
                    walk += f" (best walking COT {b['cot']:.4f}, run {b['index']})"
            lines.append(f"verified: {ver}/{len(ok)}{walk}")
        return "\n".join(lines)

    def __repr__(self):
        return f"SweepResult({self.terrain!r}, n={self.n}, converged={len(self.converged)})"


def _run_path(store: Path, i: int) -> Path:
    return Path(store) / f"run_{i:06d}.npz"


def _params(terrain, seed, nodes, guess, settings, ipopt_options, robot=None) -> dict:
    """What a store's runs are determined by (its identity, ``sweep.json``): the terrain, base seed,
    nodes, guess kind, the NLP settings resolved for the terrain (every default written out),
    the IPOPT options over the defaults, the robot, and the store format. The package version is
    recorded (``made_by``) but not compared: a release that leaves the NLP as it was resumes a
    store; one that changes it is refused, naming what changed."""
    from ._version import __version__
    from .nlp.problem import check_nodes
    from .nlp.settings import Settings
    from .solve import DEFAULT_IPOPT
    resolved = Settings.from_kwargs(**settings).for_terrain(terrain)  # bad settings fail here, naming the field
    check_nodes(nodes, 4)
    ipopt = dict(DEFAULT_IPOPT)
    ipopt.update(ipopt_options)
    out = dict(store_format=STORE_FORMAT, terrain=repr(terrain), seed=int(seed), nodes=[int(k) for k in nodes],
               guess=str(guess), settings=json.loads(json.dumps(settings)), nlp=json.loads(json.dumps(resolved.as_dict())),
               ipopt_options=json.loads(json.dumps(ipopt)), made_by=__version__)
    if robot is not None:  # the default robot (AMBER 3, 33.4 kg) is left out
        from .model import RobotModel
        if not isinstance(robot, RobotModel):
            raise TypeError(f"robot: expected a RobotModel, got {type(robot).__name__}")
        if not robot.spec:
            raise ValueError("robot: a RobotModel without a spec cannot be rebuilt in the workers")
        out["robot"] = json.loads(json.dumps(robot.spec))
    return out


#: recorded in sweep.json but not part of a store's identity
_NOT_IDENTITY = ("made_by", "settings")


def _differences(have: dict, want: dict, prefix="") -> list:
    """``name: stored X, asked Y`` for every entry that differs (nested dicts by their keys)."""
    out = []
    for k in list(want) + [k for k in have if k not in want]:
        a, b = have.get(k), want.get(k)
        if isinstance(a, dict) and isinstance(b, dict):
            out += _differences(a, b, f"{prefix}{k}.")
        elif a != b:
            out.append(f"{prefix}{k}: stored {a!r}, asked {b!r}")
    return out


def _load_store(store: Path, params: dict) -> dict:
    """Records already in the store, after checking its identity (:func:`_params`)."""
    man = store / "sweep.json"
    if man.exists():
        have = json.loads(man.read_text())
        if have.get("store_format") != params["store_format"]:
            raise StoreMismatch(f"store: {str(store)!r} is of store format {have.get('store_format', 0)!r} "
                                f"(made by amber_opt {have.get('made_by', have.get('version', '?'))}), this "
                                f"version reads format {params['store_format']}; use another store")
        diff = _differences({k: v for k, v in have.items() if k not in _NOT_IDENTITY},
                            {k: v for k, v in params.items() if k not in _NOT_IDENTITY})
        if diff:
            raise StoreMismatch(f"store: {str(store)!r} holds runs of another NLP or study ("
                                + "; ".join(diff[:5]) + ("; ..." if len(diff) > 5 else "") + "); use another store")
    elif any(store.glob("run_*.npz")):
        raise StoreMismatch(f"store: {str(store)!r} holds run files but no sweep.json; use another store")
    else:
        store.mkdir(parents=True, exist_ok=True)
        tmp = man.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(params, indent=1))
        os.replace(tmp, man)
    out = {}
    for p in sorted(store.glob("run_*.npz")):
        try:
            with np.load(p, allow_pickle=False) as z:
                meta = read_meta(z)
        except Exception:  # a torn file cannot exist (atomic writes), but a foreign one may
            continue
        rec = meta.get("sweep_record")
        if rec is not None:
            out[int(rec["index"])] = rec
    return out


def _write_run(store: Path, rec: dict, g, params: dict, keep_trajectories: bool = True):
    """One run file, atomically: the GaitResult format plus the sweep record
    (trajectories for converged runs only)."""
    path = _run_path(store, rec["index"])
    extra = dict(sweep_record=rec, sweep_params=params)
    if g is not None:
        g.save(path, extra=extra, trajectories=g.success and keep_trajectories)
        return
    tmp = path.with_name(path.name + ".part.npz")
    np.savez(tmp, meta=meta_array(extra))
    os.replace(tmp, path)


def load_sweep(store) -> SweepResult:
    """The runs stored in ``store`` (no solving), in index order."""
    store = Path(store)
    man = store / "sweep.json"
    if not man.exists():
        raise FileNotFoundError(f"store: no sweep in {str(store)!r} (sweep.json missing)")
    params = json.loads(man.read_text())
    recs = _load_store(store, params)
    return SweepResult(terrain_from_repr(params["terrain"]), params, [recs[i] for i in sorted(recs)], store)


def sweep(terrain, n: int = 200, seed: int = 0, store="runs/sweep", executor: Executor | None = None,
          nodes=(21, 21, 21, 5), progress: bool = True, workers: int | None = None,
          max_wall_time: float = DEFAULT_WALL_TIME, guess: str = "rand", ipopt_options: dict | None = None,
          keep_trajectories: bool = True, robot=None, simulate: int = 0, preset: str | None = None,
          **solve_settings) -> SweepResult:
    """Solve ``terrain`` from ``n`` seeded random guesses; resumable, parallel.

    Parameters
    ----------
    terrain : Terrain
    n : int, default 200
        Number of runs (the paper's study: 200 per terrain).
    seed : int, default 0
        Base seed; run i starts from the guess seed ``run_seed(seed, i)``.
    store : path or None, default "runs/sweep"
        Directory of run files (see the module doc). None keeps results in
        memory only (nothing resumable).
    executor : concurrent.futures.Executor, optional
        Default: a process pool of ``workers`` (default one per core). Dask:
        ``distributed.Client(...).get_executor()``.
    nodes : tuple of odd int, default (21, 21, 21, 5)
    progress : bool, default True
        A tqdm bar: runs done, converged so far, best COT, ETA.
    max_wall_time : float, default 900
        Per-run wall-time limit (s), IPOPT's ``max_wall_time``.
    guess : str, default "rand"
        Guess kind (see :meth:`GaitNLP.random_guess`).
    ipopt_options : dict, optional
    robot : RobotModel, optional
        Default AMBER 3 at the paper's mass; any model with a ``spec``
        (``load_amber3(mass)``, ``RobotModel.from_urdf``), rebuilt in each worker.
    keep_trajectories : bool, default True
        Store the trajectories of converged runs. False keeps only each run's
        record and figures (a few kB a run instead of about 70 kB at paper
        nodes: a study's store small enough to keep under version control).
    simulate : int, default 0
        Also walk every converged gait ``simulate`` steps in MuJoCo (the
        default controller, undisturbed; :func:`amber_opt.sim.validate.walk_test`),
        in its worker; the record says whether it walked (``walks``), how far
        (``sim_steps``), why it stopped (``sim_reason``) and the largest share
        of time a joint spent at its torque limit. Needs ``mujoco``.
    preset : {"paper", "walk"} or None
        A named set of settings for the terrain (:mod:`amber_opt.presets`),
        resolved here; explicit settings win. The store records the resolved
        settings and the preset's name.
    **solve_settings
        NLP settings (:class:`amber_opt.nlp.Settings`), the same for every run.
    """
    terrain = as_terrain(terrain)
    if preset is not None:
        from .presets import apply_preset
        solve_settings = apply_preset(preset, terrain, solve_settings)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n: expected a positive number of runs, got {n!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: expected an integer >= 0, got {seed!r}")
    if not (isinstance(max_wall_time, (int, float)) and max_wall_time > 0):
        raise ValueError(f"max_wall_time: expected seconds > 0, got {max_wall_time!r}")
    if executor is not None and not isinstance(executor, Executor):
        raise TypeError(f"executor: expected a concurrent.futures.Executor, got {type(executor).__name__}")
    if isinstance(simulate, bool) or not isinstance(simulate, (int, np.integer)) or simulate < 0:
        raise ValueError(f"simulate: expected a number of steps >= 0, got {simulate!r}")
    if simulate:
        from .sim.mujoco_model import import_mujoco
        import_mujoco()  # a missing mujoco fails here, before any run
    opts = dict(ipopt_options or {})
    opts.setdefault("max_wall_time", float(max_wall_time))
    params = _params(terrain, seed, nodes, guess, solve_settings, opts, robot)
    if simulate:  # left out at 0, so stores made before the option still match
        params["simulate"] = int(simulate)
    if preset is not None:
        params["preset"] = preset
    store_p = None if store is None else Path(store)
    done = _load_store(store_p, params) if store_p is not None else {}
    todo = [i for i in range(n) if i not in done]
    gaits = {}
    t0 = time.time()
    bar = _bar(progress, n, len(done), terrain)
    state = dict(conv=sum(1 for i, r in done.items() if i < n and r["success"]),
                 best=min((r["cot"] for i, r in done.items() if i < n and r["success"]), default=math.nan))

    def finish(i, g, err, status=None):
        if g is not None and g.status == "Interrupted":
            return  # Ctrl-C reached the worker: not a result, solved again next time
        rec = _record(i, run_seed(seed, i), g, err, status)
        done[i] = rec
        if store_p is not None:
            _write_run(store_p, rec, g, params, keep_trajectories)
        elif g is not None and g.success:
            gaits[i] = g
        if rec["success"]:
            state["conv"] += 1
            state["best"] = rec["cot"] if math.isnan(state["best"]) else min(state["best"], rec["cot"])
        if bar is not None:
            bar.set_postfix(converged=state["conv"], best_cot=f"{state['best']:.4f}", refresh=False)
            if bar.n + 1 >= bar.total:
                bar.n += 1  # the last run: close() draws the final line, once
            else:
                bar.update(1)

    try:
        if todo:
            if executor is not None:
                _run_on(executor, params, todo, finish)
            else:
                _run_local(params, todo, finish, workers or os.cpu_count() or 1)
    finally:
        if bar is not None:
            bar.close()
    missing = [i for i in range(n) if i not in done]
    if missing:  # only interrupted runs can be missing
        raise KeyboardInterrupt(f"sweep interrupted: {len(missing)} of {n} runs not finished; "
                                f"call again with the same store to resume")
    recs = [done[i] for i in range(n)]
    return SweepResult(terrain, params, recs, store_p, time.time() - t0, len(todo), dict(gaits=gaits))


def _bar(progress, n, initial, terrain):
    if not progress:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return None
    return tqdm(total=n, initial=initial, desc=f"sweep {terrain!r}", unit="run", dynamic_ncols=True)


def _run_on(executor, params, todo, finish):
    futs = {executor.submit(_solve_run, params, i): i for i in todo}
    try:
        for f in as_completed(futs):
            i = futs[f]
            try:
                _, g, err = f.result()
                finish(i, g, err)
            except Exception as e:  # the worker died (Dask: KilledWorker) or the task could not run
                finish(i, None, f"{type(e).__name__}: {e}", "Worker_Crashed")
    except KeyboardInterrupt:
        for f in futs:
            f.cancel()
        raise


def _exit_with_parent(parent: int, period: float = 1.0):
    """Pool worker initializer: a daemon thread ends this process when its
    parent is gone (a sweep killed hard leaves no worker behind)."""
    import threading

    def watch():
        while True:
            time.sleep(period)
            if os.getppid() != parent:
                os._exit(0)
    threading.Thread(target=watch, daemon=True, name="amber-opt-parent-watch").start()


def _pool(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(workers, initializer=_exit_with_parent, initargs=(os.getpid(),))


def _run_local(params, todo, finish, workers):
    """Process pool; a broken pool is rebuilt, suspects are retried alone."""
    pending = list(todo)
    suspects: list = []
    while pending or suspects:
        if suspects:  # one at a time, so a crash names its run
            i = suspects.pop(0)
            with _pool(1) as ex:
                try:
                    _, g, err = ex.submit(_solve_run, params, i).result()
                    finish(i, g, err)
                except BrokenProcessPool as e:
                    finish(i, None, f"the worker process died while solving this run ({e})", "Worker_Crashed")
            continue
        ex = _pool(min(workers, len(pending)))
        futs = {ex.submit(_solve_run, params, i): i for i in pending}
        pending = []
        finished = set()
        try:
            for f in as_completed(futs):
                i = futs[f]
                try:
                    _, g, err = f.result()
                except BrokenProcessPool:
                    break
                finish(i, g, err)
                finished.add(i)
        except KeyboardInterrupt:
            for f in futs:
                f.cancel()
            ex.shutdown(wait=False, cancel_futures=True)
            for p in list(getattr(ex, "_processes", {}).values()):
                p.terminate()
            raise
        ex.shutdown(wait=True, cancel_futures=True)
        # the pool broke: the runs in flight (the first unfinished ones, in
        # submission order) are suspects and run alone; the rest go back
        unfinished = [i for i in futs.values() if i not in finished]
        suspects.extend(unfinished[:workers])
        pending = unfinished[workers:]
