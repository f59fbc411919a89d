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

Executors (:mod:`amber_opt.experiments.executor`). Default: a local process
pool with one worker per core (MUMPS is not thread-safe and cyipopt problems do
not pickle, so every worker builds its own NLP and is shipped only the terrain,
seed and settings). Any ``concurrent.futures.Executor`` works, e.g. Dask's
``distributed.Client(address).get_executor()``. A run whose worker dies is
retried alone once; if it kills its worker again it is recorded as failed
(status ``Worker_Crashed``) and the sweep goes on. Each run is
:func:`solve_run` unless ``run=`` names another function of the same form.
"""
from __future__ import annotations

import json
import math
import time
import traceback
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..ipopt import check_ipopt_options
from ..terrain import as_terrain, terrain_from_repr
from ..validation import check_number
from .executor import run_indices
from .records import RECORD_FIELDS, make_record, run_seed  # noqa: F401  (public through amber_opt.sweep)
from .store import StoreMismatch, load_records, run_path, store_identity, write_run  # noqa: F401

DEFAULT_WALL_TIME = 900.0  # s: above the slowest run's 1500 iterations, so the cap decides, not the CPU


def solve_run(params: dict, i: int):
    """One run of a sweep, in its worker: build the NLP here, solve run ``i`` from its seed,
    verify it (and walk it, with ``simulate``); ``(i, GaitResult, None)``, or ``(i, None,
    traceback)`` when it raised (a failed run; the sweep goes on)."""
    from ..solve import solve_gait  # its threads are the solve's (amber_opt.machine.solve_threads)
    try:
        robot = None
        if params.get("robot"):
            from ..model import robot_from_spec
            robot = robot_from_spec(params["robot"])
        g = solve_gait(terrain_from_repr(params["terrain"]), seed=run_seed(params["seed"], i),
                       nodes=tuple(params["nodes"]), ipopt_options=dict(params["ipopt_options"]),
                       guess=params["guess"], robot=robot, **params["settings"])
        if g.success:  # every converged run is checked independently (verify), here in the worker
            from ..verify import verify
            rep = verify(g)
            g.stats["verify"] = dict(ok=bool(rep.ok), failed=[c.name for c in rep.checks if not c.passed],
                                     values={c.name: float(c.value) for c in rep.checks})
            if params.get("simulate"):  # and walked in MuJoCo (the default controller, undisturbed)
                from ..sim.validate import walk_test
                g.stats["walk"] = walk_test(g, steps=int(params["simulate"])).as_record()
        return i, g, None
    except Exception:  # recorded as a failed run, the sweep goes on
        return i, None, traceback.format_exc()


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
        from ..result import GaitResult
        return GaitResult.load(run_path(self.store, r["index"]))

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
            cm = np.array([r["cot_motion"] for r in ok if r.get("verified") and r.get("cot_motion") is not None])
            if cm.size:  # what a gait figure is quoted as: the COT of the motion, verified runs only
                lines.append(f"COT of the motion (verified runs): min {cm.min():.4f} / median {np.median(cm):.4f} / "
                             f"max {cm.max():.4f}")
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


def load_sweep(store) -> SweepResult:
    """The runs stored in ``store`` (no solving), in index order."""
    store = Path(store)
    man = store / "sweep.json"
    if not man.exists():
        raise FileNotFoundError(f"store: no sweep in {str(store)!r} (sweep.json missing)")
    params = json.loads(man.read_text())
    recs = load_records(store, params)
    return SweepResult(terrain_from_repr(params["terrain"]), params, [recs[i] for i in sorted(recs)], store)


def sweep(terrain, n: int = 200, seed: int = 0, store="runs/sweep", executor: Executor | None = None,
          nodes=(21, 21, 21, 5), progress: bool = True, workers: int | None = None,
          max_wall_time: float = DEFAULT_WALL_TIME, guess: str = "rand", ipopt_options: dict | None = None,
          keep_trajectories: bool = True, robot=None, simulate: int = 0, preset: str | None = None,
          run=None, **solve_settings) -> SweepResult:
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
    run : callable, optional
        What solves one run: ``run(params, i) -> (i, GaitResult or None, error or None)``, a
        module-level function (workers import it); default :func:`solve_run`.
    **solve_settings
        NLP settings (:class:`amber_opt.nlp.Settings`), the same for every run.
    """
    terrain = as_terrain(terrain)
    if preset is not None:
        from ..presets import apply_preset
        solve_settings = apply_preset(preset, terrain, solve_settings)
    check_number("n", n, lo=1, integer=True, what="a number of runs")
    check_number("seed", seed, lo=0, integer=True)
    check_number("max_wall_time", max_wall_time, lo=0, lo_open=True, unit="s")
    check_number("workers", workers, lo=1, integer=True, allow_none=True)
    if executor is not None and not isinstance(executor, Executor):
        raise TypeError(f"executor: expected a concurrent.futures.Executor, got {type(executor).__name__}")
    check_number("simulate", simulate, lo=0, integer=True, what="a number of steps")
    if simulate:
        from ..sim.mujoco_model import import_mujoco
        import_mujoco()  # a missing mujoco fails here, before any run
    opts = check_ipopt_options(ipopt_options)
    opts.setdefault("max_wall_time", float(max_wall_time))
    params = store_identity(terrain, seed, nodes, guess, solve_settings, opts, robot)
    if simulate:  # left out at 0, so stores made before the option still match
        params["simulate"] = int(simulate)
    if preset is not None:
        params["preset"] = preset
    store_p = None if store is None else Path(store)
    done = load_records(store_p, params) if store_p is not None else {}
    todo = [i for i in range(n) if i not in done]
    gaits = {}
    t0 = time.time()
    bar = _bar(progress, n, len(done), terrain)
    state = dict(conv=sum(1 for i, r in done.items() if i < n and r["success"]),
                 best=min((r["cot"] for i, r in done.items() if i < n and r["success"]), default=math.nan))

    def finish(i, g, err, status=None):
        if g is not None and g.status == "Interrupted":
            return  # Ctrl-C reached the worker: not a result, solved again next time
        rec = make_record(i, run_seed(seed, i), g, err, status)
        done[i] = rec
        if store_p is not None:
            write_run(store_p, rec, g, params, keep_trajectories)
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
            run_indices(run or solve_run, params, todo, finish, executor=executor, workers=workers)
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
