"""Shared helpers for the benchmark scripts: header (command, cores, versions)."""
from __future__ import annotations

import os
import platform
import sys


def header() -> str:
    import numpy
    import pinocchio
    import scipy
    try:
        import cyipopt
        cy = cyipopt.__version__
    except Exception:  # pragma: no cover
        cy = "missing"
    import amber_opt
    from amber_opt.machine import machine_id
    lines = [
        f"command : {' '.join([os.path.basename(sys.executable)] + sys.argv)}",
        f"machine : {machine_id()}, Python {platform.python_version()}",
        f"versions: amber_opt {amber_opt.__version__}, pinocchio {pinocchio.__version__}, cyipopt {cy}, "
        f"numpy {numpy.__version__}, scipy {scipy.__version__}",
    ]
    return "\n".join(lines)


def single_thread_env():
    for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(k, "1")


def parse_kv(items) -> dict:
    """KEY=VALUE strings to a dict (the CLI's parser, one implementation)."""
    from amber_opt.cli import parse_kv as _parse
    return _parse(items, "--set/--ipopt")
