"""A sweep run's record: the fields every run has (public: ``SweepResult.table()`` rows), made
from its GaitResult; and the seed of each run."""
from __future__ import annotations

import math

import numpy as np

#: the fields of every per-run record (public: SweepResult.table() rows)
RECORD_FIELDS = ("index", "seed", "success", "status", "cot", "solve_time", "iterations", "dt", "durations",
                 "step_time", "speed", "step_length", "max_violation", "verified", "verify_failed", "error",
                 "walks", "sim_steps", "sim_reason", "sim_saturation", "refined", "machine",
                 "sim_cause", "sim_cause_detail", "cot_motion", "residual", "energy_balance", "threads",
                 "blas_kernels", "restarted")


def run_seed(seed: int, i: int) -> int:
    """Guess seed of run ``i`` of a sweep with base ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(i)]).generate_state(1)[0])


def make_record(i: int, seed: int, g=None, error: str | None = None, status: str | None = None) -> dict:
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
    (``Settings.refine``; None when it was off); ``restarted``: how many times a run that
    stopped at IPOPT's iteration cap was solved again from its last point
    (``GaitResult.restarts``; None when it was off); ``machine``: where the run was solved
    (:func:`amber_opt.machine.machine_id`; the solve's path depends on the CPU); ``threads``:
    the BLAS / OpenMP thread counts it was solved with (:func:`amber_opt.machine.solve_threads`;
    None for runs written before they were recorded); ``blas_kernels``: the OpenBLAS kernels
    it computed with (:func:`amber_opt.machine.blas_kernels`; None before they were recorded)."""
    walk = dict(walks=None, sim_steps=None, sim_reason=None, sim_saturation=None, sim_cause=None,
                sim_cause_detail=None)
    if g is None:
        return dict(index=i, seed=seed, success=False, status=status or "Python_Exception", cot=math.nan,
                    solve_time=math.nan, iterations=0, dt=[], durations=[], step_time=math.nan, speed=math.nan,
                    step_length=math.nan, max_violation=math.nan, verified=None, verify_failed=[], error=error,
                    refined=None, restarted=None, machine=None, threads=None, blas_kernels=None,
                    cot_motion=math.nan, residual=math.nan, energy_balance=math.nan, **walk)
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
                refined=refined_count(g), restarted=g.restarts, machine=g.stats.get("machine"),
                threads=g.stats.get("threads"), blas_kernels=g.stats.get("blas_kernels"), **motion_fields(g), **walk)


def motion_fields(g) -> dict:
    """cot_motion, residual, energy_balance of a run (NaN where not converged or not recorded)."""
    out = dict(cot_motion=math.nan, residual=math.nan, energy_balance=math.nan)
    if not g.success:
        return out
    out["cot_motion"] = float(g.stats.get("cot_variants", {}).get("motion", math.nan))
    vals = (g.stats.get("verify") or {}).get("values", {})
    out["residual"] = float(vals.get("between-node dynamics", math.nan))
    out["energy_balance"] = float(vals.get("energy balance (rel)", math.nan))
    return out


def refined_count(g) -> int | None:
    """Refinement solves of a run (``GaitResult.stats["refine"]``), None without refinement."""
    log = g.stats.get("refine")
    return None if log is None else sum(bool(r["solved_again"]) for r in log)
