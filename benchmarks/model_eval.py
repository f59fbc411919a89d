"""Time per node of all model terms and derivatives: the batched path and the per-node reference.

    python benchmarks/model_eval.py [--calls 3000]

The solver's path is the batched one (amber_opt.nlp.evaluation.Evaluator at paper
nodes, fresh x every call): its time divided by the 68 nodes, with the
Pinocchio calls and the batched contact algebra shown apart. The per-node
reference (NodeTerms.calc) and the Pinocchio calls alone are timed for
comparison. Prints median (min-max) over batches.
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
    # the batched path at paper nodes: fresh points, per node
    from amber_opt import Flat, GaitNLP
    nlp = GaitNLP(Flat(), nodes=(21, 21, 21, 5))
    N = nlp.layout.N
    xs = [nlp.random_guess(s_, "uniform") for s_ in range(20)]
    it = iter(range(10 ** 9))

    def fresh(deriv):
        return lambda: nlp.evaluator(xs[next(it) % len(xs)], deriv)
    per = lambda t: tuple(x / N for x in t)  # noqa: E731
    rows.append((f"batched, all terms + derivatives (/{N} nodes)", per(timeit(fresh(True), max(1, a.calls // 50), 7))))
    rows.append((f"batched, values only (/{N} nodes)", per(timeit(fresh(False), max(1, a.calls // 50), 7))))
    E = nlp.evaluator(xs[0], True)
    bt = nlp.evaluator.batch

    def algebra():
        pos, J, P = bt.points(E.q, E.Jw)
        H = bt.hessians(P)
        bt.velocities(J, H, E.v)
        bt.accelerations(J, H, P, E.v, E.a)
        bt.jtf_dq(H, E.F)
    rows.append((f"  of which contact algebra (/{N} nodes)", per(timeit(algebra, max(1, a.calls // 50), 7))))
    for name, (med, lo, hi) in rows:
        print(f"{name:<45} {med:7.1f} us  ({lo:.1f}-{hi:.1f})")


if __name__ == "__main__":
    main()
