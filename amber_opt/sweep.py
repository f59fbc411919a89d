"""Multi-start sweeps: one terrain solved from many seeded random guesses (Sec. V-C, Fig. 6).

The public import path of :mod:`amber_opt.experiments.sweep` (what it does, its store and its
executors are documented there).
"""
from .experiments.records import RECORD_FIELDS, run_seed  # noqa: F401
from .experiments.store import STORE_FORMAT, StoreMismatch  # noqa: F401
from .experiments.sweep import DEFAULT_WALL_TIME, SweepResult, load_sweep, solve_run, sweep  # noqa: F401

__all__ = ["sweep", "load_sweep", "SweepResult", "StoreMismatch", "RECORD_FIELDS", "run_seed", "solve_run",
           "STORE_FORMAT", "DEFAULT_WALL_TIME"]
