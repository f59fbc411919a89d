"""The IPOPT adapter: the default options, cyipopt's problem protocol around a GaitNLP, and one
run of IPOPT with its status.

Defaults (each measured, see benchmarks/README.md): L-BFGS Hessian with 25 pairs (no second
derivatives), MUMPS with the AMD ordering (``mumps_pivot_order=0``: less time per iteration than
METIS, AMF, QAMD or MUMPS's automatic choice on this KKT system), at most 1500 iterations and 900 s
(a run past them ends as ``Maximum_Iterations_Exceeded`` or ``Maximum_WallTime_Exceeded``, a
recorded failure), no licence banner (``sb``), adaptive barrier update, user scaling from
:meth:`GaitNLP.scaling` (variables and rows divided by their typical sizes), ``tol = 1e-3`` on IPOPT's
scaled optimality error (FROST's default) with the absolute constraint violation held to
``constr_viol_tol = 1e-6`` (N m, m, m/s in the rows' own units), so a converged gait satisfies its
dynamics at the nodes to 1e-6.
"""
from __future__ import annotations

import os
import sys
import time
import traceback
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .machine import blas_kernels, solve_threads
from .validation import check_number

if TYPE_CHECKING:  # annotations only: the adapter does not import the NLP
    from .nlp import GaitNLP

DEFAULT_IPOPT = dict(
    hessian_approximation="limited-memory",
    limited_memory_max_history=25,
    mu_strategy="adaptive",
    linear_solver="mumps",
    mumps_pivot_order=0,
    tol=1e-3,
    constr_viol_tol=1e-6,
    max_iter=1500,
    max_wall_time=900.0,
    print_level=0,
    sb="yes",
)

STATUS_TEXT = {
    0: "Solve_Succeeded", 1: "Solved_To_Acceptable_Level", 2: "Infeasible_Problem_Detected",
    3: "Search_Direction_Becomes_Too_Small", 4: "Diverging_Iterates", 5: "User_Requested_Stop",
    6: "Feasible_Point_Found", -1: "Maximum_Iterations_Exceeded", -2: "Restoration_Failed",
    -3: "Error_In_Step_Computation", -4: "Maximum_CpuTime_Exceeded", -5: "Maximum_WallTime_Exceeded",
    -10: "Not_Enough_Degrees_Of_Freedom", -11: "Invalid_Problem_Definition", -12: "Invalid_Option",
    -13: "Invalid_Number_Detected", -100: "Unrecoverable_Exception", -101: "NonIpopt_Exception_Thrown",
    -102: "Insufficient_Memory", -199: "Internal_Error",
}


class _Callbacks:
    """cyipopt problem object around a GaitNLP: counts iterations, catches
    exceptions (re-raised after the solve) and Ctrl-C (stops, returns the iterate)."""

    def __init__(self, nlp: GaitNLP, progress=None):
        self.nlp = nlp
        self.iterations = 0
        self.regularized = 0
        self.restoration = 0
        self.error = None
        self.exc = None
        self.interrupted = False
        self.t_callbacks = 0.0
        self.progress = progress
        self.last = (float("nan"),) * 3

    def _wrap(self, fun, x, fallback):
        if self.exc is not None or self.interrupted:
            return fallback
        t = time.perf_counter()
        try:
            return fun(x)
        except KeyboardInterrupt:
            self.interrupted = True
            return fallback
        except Exception as e:  # surfaced after the solve
            self.exc = e
            self.error = traceback.format_exc()
            return fallback
        finally:
            self.t_callbacks += time.perf_counter() - t

    def objective(self, x):
        return self._wrap(self.nlp.objective, x, 0.0)

    def gradient(self, x):
        return self._wrap(self.nlp.gradient, x, np.zeros(self.nlp.n))

    def constraints(self, x):
        return self._wrap(self.nlp.constraints, x, np.zeros(self.nlp.m))

    def jacobian(self, x):
        return self._wrap(self.nlp.jacobian, x, np.zeros(self.nlp.nnz))

    def jacobianstructure(self):
        return self.nlp.jacobianstructure()

    def intermediate(self, alg_mod, iter_count, obj_value, inf_pr, inf_du, mu, d_norm,
                     regularization_size, alpha_du, alpha_pr, ls_trials):
        self.iterations = iter_count
        self.last = (float(inf_pr), float(inf_du), float(mu))
        if regularization_size > 0:
            self.regularized += 1
        if alg_mod == 1:
            self.restoration += 1
        if self.progress is not None:
            try:
                self.progress(iter_count, obj_value, inf_pr, inf_du)
            except KeyboardInterrupt:
                self.interrupted = True
        return not (self.interrupted or self.exc is not None)


class _stdout_to_devnull:
    """Silence file descriptor 1 (IPOPT's C++ output) for a moment; Python's own
    stdout is flushed first. A no-op where descriptors cannot be duplicated."""

    def __enter__(self):
        try:
            sys.stdout.flush()
            self._saved = os.dup(1)
            self._null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(self._null, 1)
        except (OSError, ValueError, AttributeError):
            self._saved = None
        return self

    def __exit__(self, *exc):
        if self._saved is not None:
            os.dup2(self._saved, 1)
            os.close(self._saved)
            os.close(self._null)
        return False


@dataclass
class IpoptRun:
    """One run of IPOPT: the last iterate ``x``, IPOPT's status ``code`` and its name ``status``
    ("Interrupted" after Ctrl-C), ``success`` (code 0 and not interrupted), ``iterations``,
    ``time`` (s), the ``options`` it ran with and ``stats`` (iterations with regularization and
    in restoration, time in our callbacks, the final infeasibilities and barrier)."""

    x: np.ndarray
    code: int
    status: str
    success: bool
    iterations: int
    time: float
    options: dict
    stats: dict = field(default_factory=dict)
    #: multipliers of the rows IPOPT saw and of the variables' bounds, at ``x``
    mult_g: np.ndarray | None = None
    mult_x_L: np.ndarray | None = None
    mult_x_U: np.ndarray | None = None


#: ranges of the IPOPT options users set most, checked before IPOPT sees them (IPOPT's own refusal
#: does not say which rule an option broke)
OPTION_RANGES = dict(max_iter=dict(lo=0, integer=True), max_wall_time=dict(lo=0, lo_open=True, unit="s"),
                     max_cpu_time=dict(lo=0, lo_open=True, unit="s"), tol=dict(lo=0, lo_open=True),
                     acceptable_tol=dict(lo=0, lo_open=True), constr_viol_tol=dict(lo=0, lo_open=True),
                     print_level=dict(lo=0, hi=12, integer=True),
                     limited_memory_max_history=dict(lo=0, integer=True))


def check_ipopt_options(opts) -> dict:
    """``opts`` as a dict whose common numeric options are in range; an error names the option."""
    if opts is None:
        return {}
    if not isinstance(opts, dict):
        raise TypeError(f"ipopt_options: expected a dict, got {opts!r}")
    for k, rng in OPTION_RANGES.items():
        if k in opts:
            check_number(f"ipopt_options: {k}", opts[k], **rng)
    return dict(opts)


def _add_options(prob, opts: dict):
    for k, v in opts.items():
        try:
            with _stdout_to_devnull():   # IPOPT explains a rejected option on stdout; we say it once
                prob.add_option(k, v)
        except TypeError:
            # IPOPT's real-valued options reject Python ints (e.g. tol=1): retry as float
            try:
                if isinstance(v, int) and not isinstance(v, bool):
                    with _stdout_to_devnull():
                        prob.add_option(k, float(v))
                else:
                    raise TypeError
            except TypeError:
                raise ValueError(f"ipopt_options: IPOPT rejected option {k}={v!r} (an unknown name, a wrong type or "
                                 "a value out of range; see IPOPT's options reference)") from None


def warm_start_options(mu: float | None) -> dict:
    """IPOPT's options for a start from a solution's primal point and multipliers
    (:data:`WARM_START_IPOPT`), its barrier parameter ``mu_init`` the solution's final one (within
    ``[1e-9, 1e-4]``; 1e-6 when unknown)."""
    mu = 1e-6 if mu is None or not np.isfinite(mu) else min(max(float(mu), 1e-9), 1e-4)
    return dict(WARM_START_IPOPT, mu_init=mu)


#: a start from a solution with its multipliers: IPOPT keeps the point and the multipliers instead of
#: pushing them off the bounds (benchmarks/README.md, "Warm starts")
WARM_START_IPOPT = dict(warm_start_init_point="yes", warm_start_bound_push=1e-9, warm_start_bound_frac=1e-9,
                        warm_start_slack_bound_push=1e-9, warm_start_slack_bound_frac=1e-9,
                        warm_start_mult_bound_push=1e-9)


def run_ipopt(nlp, x0, ipopt_options: dict | None = None, scaling=True, progress=None,
              multipliers: tuple | None = None, mu_init: float | None = None) -> IpoptRun:
    """Solve ``nlp`` (a GaitNLP) from ``x0`` with :data:`DEFAULT_IPOPT` updated by ``ipopt_options``.
    ``scaling``: True or "basic" for :meth:`GaitNLP.scaling`, False for IPOPT's own.
    ``progress(iter, obj, inf_pr, inf_du)`` is called every iteration. An exception in a callback is
    raised after the solve (``RuntimeError``); a solver failure is a run with its status.
    ``multipliers``: ``(mult_g, mult_x_L, mult_x_U)`` of a solution of an NLP of the same size, to
    start from with :func:`warm_start_options` (``mu_init`` the solution's final barrier
    parameter); ``ipopt_options`` still win."""
    import cyipopt
    opts = dict(DEFAULT_IPOPT)
    if multipliers is not None:
        lam, zl, zu = (np.asarray(a, float) for a in multipliers)
        if lam.shape != (nlp.m,) or zl.shape != (nlp.n,) or zu.shape != (nlp.n,):
            raise ValueError(f"multipliers: expected ({nlp.m},), ({nlp.n},), ({nlp.n},), got {lam.shape}, {zl.shape}, "
                             f"{zu.shape}")
        opts.update(warm_start_options(mu_init))
    opts.update(check_ipopt_options(ipopt_options))
    cb = _Callbacks(nlp, progress)
    prob = cyipopt.Problem(n=nlp.n, m=nlp.m, problem_obj=cb, lb=nlp.lb, ub=nlp.ub, cl=nlp.cl, cu=nlp.cu)
    if scaling:
        so, xs, gs = nlp.scaling("basic" if scaling is True else scaling)
        prob.set_problem_scaling(so, xs, gs)
        opts.setdefault("nlp_scaling_method", "user-scaling")
        if opts["nlp_scaling_method"] is None:
            opts.pop("nlp_scaling_method")
    _add_options(prob, opts)
    with solve_threads() as threads:
        t0 = time.perf_counter()
        if multipliers is None:
            x, info = prob.solve(x0)
        else:
            x, info = prob.solve(x0, lagrange=lam, zl=zl, zu=zu)
        elapsed = time.perf_counter() - t0
    if cb.exc is not None:
        raise RuntimeError(f"exception in an NLP callback during the solve:\n{cb.error}") from cb.exc
    code = int(info["status"])
    if code == -12 and str(opts.get("linear_solver", "")).startswith("ma"):
        raise ValueError(f"ipopt_options: linear_solver={opts['linear_solver']!r} is not available in this "
                         "Ipopt (HSL not installed); use 'mumps'")
    msg = info["status_msg"]
    status = STATUS_TEXT.get(code, msg.decode() if isinstance(msg, bytes) else str(msg))
    if cb.interrupted:
        status = "Interrupted"
    stats = dict(regularized_iterations=cb.regularized, restoration_iterations=cb.restoration,
                 callback_time=cb.t_callbacks, final_inf_pr=cb.last[0], final_inf_du=cb.last[1],
                 final_mu=cb.last[2], threads=threads, blas_kernels=blas_kernels(),
                 warm_multipliers=multipliers is not None)
    mult = [np.asarray(info.get(k), float) if info.get(k) is not None else None
            for k in ("mult_g", "mult_x_L", "mult_x_U")]
    return IpoptRun(x=np.asarray(x, float), code=code, status=status, success=(code == 0 and not cb.interrupted),
                    iterations=cb.iterations, time=elapsed, options=opts, stats=stats, mult_g=mult[0],
                    mult_x_L=mult[1], mult_x_U=mult[2])
