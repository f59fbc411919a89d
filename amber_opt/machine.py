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

The kernels are fixed too, where they can be: OpenBLAS reads
``OPENBLAS_CORETYPE`` when it loads, so :func:`pin_blas_kernels`, called when
``amber_opt`` is imported, sets it to :data:`BLAS_CORETYPE` on an x86-64 CPU with
AVX2 and FMA (unless the user has set it, or ``AMBER_OPT_BLAS_CORETYPE=auto``).
Every OpenBLAS loaded after that (the cyipopt wheel's, under MUMPS, always is:
cyipopt is imported at the first solve; numpy's and scipy's when ``amber_opt``
is imported before numpy) computes with the same kernels on every such CPU, so a
seed takes one path on an AMD Zen 4 and a Zen 5 alike. Left to detect the CPU,
the three libraries chose different kernels on two AMD EPYC machines of this
project and the same seed ended at different gaits. The kernels in force are
recorded in ``GaitResult.stats["blas_kernels"]`` (:func:`blas_kernels`).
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

#: the OpenBLAS kernels every solve computes with on an x86-64 CPU with AVX2 and FMA
#: (:func:`pin_blas_kernels`): the widest set that every such CPU runs (an AVX-512 set would
#: leave out AVX2-only CPUs; left to itself, OpenBLAS 0.3.15 under MUMPS falls back to SSE2's
#: Barcelona kernels on a CPU newer than it knows, such as a Zen 5)
BLAS_CORETYPE = "Haswell"

#: the environment variable that overrides :data:`BLAS_CORETYPE` (``auto``: OpenBLAS detects the CPU)
PIN_VARIABLE = "AMBER_OPT_BLAS_CORETYPE"


@functools.lru_cache(maxsize=1)
def _cpu() -> tuple[str, frozenset, str]:
    """(model name, flags, ``"family F model M"`` or "") from /proc/cpuinfo where it exists."""
    model, flags, fam = platform.processor() or "unknown CPU", set(), {}
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                key, _, val = line.partition(":")
                key = key.strip().lower()
                if key in ("model name", "hardware") and model in ("unknown CPU", platform.machine()):
                    model = val.strip()
                elif key in ("flags", "features") and not flags:
                    flags = set(val.split())
                elif key in ("cpu family", "model") and key not in fam:
                    fam[key] = val.strip()
                elif not key and flags:
                    break                          # the first processor is enough
    except OSError:
        pass
    where = f"family {fam['cpu family']} model {fam['model']}" if len(fam) == 2 else ""
    return model, frozenset(flags), where


@functools.lru_cache(maxsize=1)
def machine_id() -> str:
    """``"<arch>, <CPU model>[ family F model M], <widest SIMD>, <n> cores"``, plus
    ``OPENBLAS_CORETYPE`` when it is set (a CPU's name alone does not tell its generation:
    "AMD EPYC" is a Zen 4 or a Zen 5)."""
    model, flags, where = _cpu()
    simd = next((s for s in _SIMD if s in flags), "unknown SIMD")
    name = f"{model} {where}" if where else model
    out = f"{platform.machine()}, {name}, {simd}, {os.cpu_count()} cores"
    if os.environ.get("OPENBLAS_CORETYPE"):
        out += f", OPENBLAS_CORETYPE={os.environ['OPENBLAS_CORETYPE']}"
    return out


def pin_blas_kernels() -> str | None:
    """Set ``OPENBLAS_CORETYPE`` for the OpenBLAS libraries loaded from now on; return the value
    in force (None: left to OpenBLAS). Leaves a value the user set alone; ``AMBER_OPT_BLAS_CORETYPE``
    names other kernels, or ``auto`` for none; only on x86-64 with AVX2 and FMA (the kernels'
    instructions) unless the user names them."""
    if os.environ.get("OPENBLAS_CORETYPE"):
        return os.environ["OPENBLAS_CORETYPE"]
    want = os.environ.get(PIN_VARIABLE, "").strip()
    if want.lower() == "auto":
        return None
    if not want:
        if platform.machine().lower() not in ("x86_64", "amd64") or not {"avx2", "fma"} <= _cpu()[1]:
            return None
        want = BLAS_CORETYPE
    os.environ["OPENBLAS_CORETYPE"] = want
    machine_id.cache_clear()
    return want


def blas_kernels() -> dict:
    """``{"<library> <version>": kernels}`` of every OpenBLAS loaded in this process (what
    OpenBLAS says it computes with)."""
    from threadpoolctl import threadpool_info
    return {f"{i['prefix']} {i.get('version') or ''}".strip(): i.get("architecture")
            for i in threadpool_info() if i.get("internal_api") == "openblas"}


@contextlib.contextmanager
def solve_threads(n: int | None = None):
    """Limit every BLAS and OpenMP library loaded in this process to ``n`` threads
    (default :data:`SOLVE_THREADS`) inside the block, and restore them after.
    Yields ``{"<library> <version>": threads}`` as set (the record of a solve)."""
    from threadpoolctl import threadpool_info, threadpool_limits
    n = SOLVE_THREADS if n is None else int(n)
    with threadpool_limits(limits=n):
        yield {f"{i['prefix']} {i.get('version') or ''}".strip(): int(i["num_threads"]) for i in threadpool_info()}
