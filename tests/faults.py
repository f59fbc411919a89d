"""Run functions that fail on purpose, for the tests of the sweep's machinery (workers import
them from here, so they are module-level)."""
import os

from amber_opt.sweep import solve_run


def raise_on_1(params, i):
    """Run 1 raises inside the run (a Python error in the solve); the others are solved."""
    if i == 1:
        import traceback
        try:
            raise RuntimeError("fault injected by the test suite")
        except RuntimeError:
            return i, None, traceback.format_exc()
    return solve_run(params, i)


def crash_on_1(params, i):
    """Run 1 kills its worker process (a crash in compiled code); the others are solved."""
    if i == 1:
        os._exit(3)
    return solve_run(params, i)


def interrupted_1(params, i):
    """Run 1 comes back Interrupted (Ctrl-C reached its worker)."""
    j, g, err = solve_run(params, i)
    if i == 1:
        g.status = "Interrupted"
    return j, g, err
