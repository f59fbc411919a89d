"""Time per node of all model terms and derivatives together (NodeTerms.calc).

    python benchmarks/model_eval.py [--calls 5000]

Prints median (min-max) over batches, and the Pinocchio calls alone for comparison.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header  # noqa: E402


def timeit(fun, calls, batches=7):
    for _ in range(200):
        fun()
    out = []
    for _ in range(batches):
        t = time.perf_counter()
        for _ in range(calls):
            fun()
        out.append((time.perf_counter() - t) / calls * 1e6)
    out = np.array(out)
    return np.median(out), out.min(), out.max()


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--calls", type=int, default=3000)
    a = p.parse_args(argv)
    print(header())
    import pinocchio as pin
    from amber_opt import NodeTerms, load_amber3
    r = load_amber3()
    rng = np.random.default_rng(0)
    q = np.r_[0.0, 0.8, 0.05, rng.uniform(-0.3, 0.3, 6)]
    v, acc, u = rng.normal(size=9), rng.normal(size=9), rng.normal(size=6)
    f = rng.normal(size=(4, 2)) * 100
    m, d = r.model, r.model.createData()
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rows = []
    T = NodeTerms(r)
    rows.append(("NodeTerms.calc (all terms + derivatives)", timeit(lambda: T.calc(q, v, acc, u, f), a.calls)))
    T1 = NodeTerms(r, with_acceleration=True)
    rows.append(("  ... with contact accelerations (index1)", timeit(lambda: T1.calc(q, v, acc, u, f), a.calls)))
    rows.append(("pin.computeRNEADerivatives", timeit(lambda: pin.computeRNEADerivatives(m, d, q, v, acc), a.calls)))
    fids = r.contact_frame_ids
    pts = [(m.frames[i].parentJoint, m.frames[i].placement) for i in fids]

    def kin():
        pin.computeForwardKinematicsDerivatives(m, d, q, v, acc)
        pin.updateFramePlacements(m, d)
        for fid, (j, pl) in zip(fids, pts):
            pin.getFrameJacobian(m, d, fid, LWA)
            pin.getPointVelocityDerivatives(m, d, j, pl, LWA)
    rows.append(("kinematics derivatives, 4 frames", timeit(kin, a.calls)))
    for name, (med, lo, hi) in rows:
        print(f"{name:<45} {med:7.1f} us  ({lo:.1f}-{hi:.1f})")


if __name__ == "__main__":
    main()
