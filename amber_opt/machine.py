"""Which machine a gait was solved on: the facts that change IPOPT's path.

The same seed gives the same initial guess everywhere, but the floating-point
path of a solve is not the same on every CPU: OpenBLAS (under numpy and under
the cyipopt wheel's MUMPS) picks its kernels by the CPU's widest vector
extension at load time, and a different rounding early in a long solve can
end at a different local optimum. So every solve records ``machine_id()`` in
``GaitResult.stats["machine"]`` and every sweep record carries it, and a
result can be compared with the machine it came from.

The thread counts are fixed, not inherited: :func:`solve_threads` limits every
BLAS and OpenMP library loaded in the process to :data:`SOLVE_THREADS` while
IPOPT runs, whatever ``OPENBLAS_NUM_THREADS`` or ``OMP_NUM_THREADS`` say, so
that a seed takes the same path from the CLI, the API and a sweep worker. The
counts in force are recorded in ``GaitResult.stats["threads"]``.
"""
from __future__ import annotations

import contextlib
import functools
import os
import platform

#: threads each BLAS / OpenMP library may use during a solve. One: the MUMPS
#: that the cyipopt wheel ships uses a single-threaded OpenBLAS anyway, the
#: NLP's dense blocks are too small for numpy's threads to pay, and a sweep
#: runs one solve per core.
SOLVE_THREADS = 1

#: vector extensions, widest first; the first the CPU has is reported
_SIMD = ("avx512f", "avx2", "avx", "sse4_2", "neon", "asimd")


@functools.lru_cache(maxsize=1)
def machine_id() -> str:
    """``"<arch>, <CPU model>, <widest SIMD>, <n> cores"``, plus ``OPENBLAS_CORETYPE`` when it is set."""
    model, flags = platform.processor() or "unknown CPU", set()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                key, _, val = line.partition(":")
                key = key.strip().lower()
                if key in ("model name", "hardware") and model in ("unknown CPU", platform.machine()):
                    model = val.strip()
                elif key in ("flags", "features") and not flags:
                    flags = set(val.split())
    except OSError:
        pass
    simd = next((s for s in _SIMD if s in flags), "unknown SIMD")
    out = f"{platform.machine()}, {model}, {simd}, {os.cpu_count()} cores"
    if os.environ.get("OPENBLAS_CORETYPE"):
        out += f", OPENBLAS_CORETYPE={os.environ['OPENBLAS_CORETYPE']}"
    return out


@contextlib.contextmanager
def solve_threads(n: int | None = None):
    """Limit every BLAS and OpenMP library loaded in this process to ``n`` threads
    (default :data:`SOLVE_THREADS`) inside the block, and restore them after.
    Yields ``{"<library> <version>": threads}`` as set (the record of a solve)."""
    from threadpoolctl import threadpool_info, threadpool_limits
    n = SOLVE_THREADS if n is None else int(n)
    with threadpool_limits(limits=n):
        yield {f"{i['prefix']} {i.get('version') or ''}".strip(): int(i["num_threads"]) for i in threadpool_info()}
