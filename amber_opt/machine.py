"""Which machine a gait was solved on: the facts that change IPOPT's path.

The same seed gives the same initial guess everywhere, but the floating-point
path of a solve is not the same on every CPU: OpenBLAS (under numpy and under
the cyipopt wheel's MUMPS) picks its kernels by the CPU's widest vector
extension at load time, and a different rounding early in a long solve can
end at a different local optimum. So every solve records ``machine_id()`` in
``GaitResult.stats["machine"]`` and every sweep record carries it, and a
result can be compared with the machine it came from.
"""
from __future__ import annotations

import functools
import os
import platform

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
