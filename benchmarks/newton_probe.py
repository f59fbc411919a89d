"""What an exact Hessian would buy, measured before it is built: IPOPT in Newton mode
(``hessian_approximation=exact``) against the default L-BFGS model, flat seeds at paper nodes.

    python benchmarks/newton_probe.py [--seeds 0 1] [--max-iter N] [--no-lbfgs] [--ipopt key=value ...]
    python benchmarks/newton_probe.py --init GAIT.npz [--set speed=0.6 ...]    # a warm start

The Hessian of the Lagrangian here is a *measuring instrument*, not the solver's: central
differences of the analytic gradient of the Lagrangian (sigma grad f + J^T lambda, from the
analytic Jacobian), compressed by a column colouring of its sparsity pattern (the pattern is
found once per NLP by differencing at three random points; the step durations dt_n and the
COM travel d couple a whole domain and are differenced one by one). It costs seconds per
iteration, so the wall time of a Newton solve here says nothing; what carries over to an
analytic Hessian is what does not depend on how H is computed: IPOPT's iterations, restoration
iterations, inertia corrections, MUMPS's factor size with H in the KKT matrix, and the time
IPOPT spends outside the Hessian callback (factorisations, back-solves, the other callbacks).

Each row: seed, mode, status, iterations (restoration, regularized), factor doubles at the
first factorisation, wall time, time in the Hessian callback, the rest (the projection for an
analytic Hessian plus that Hessian's own cost), COT of the motion and verify.
"""
from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, parse_kv  # noqa: E402


class FDLagrangianHessian:
    """Lower triangle of the Lagrangian's Hessian of a GaitNLP by compressed central differences
    of its analytic gradient (a benchmark instrument; the package's solver never uses it)."""

    def __init__(self, nlp, step=1e-6, points=3, threshold=1e-5):
        from scipy.optimize._numdiff import group_columns
        self.nlp, self.step = nlp, step
        n, m = nlp.n, nlp.m
        self.n, self.m = n, m
        self.jr, self.jc = nlp.jacobianstructure()
        L = nlp.layout
        self.dense = np.r_[L.dt_idx, L.d_idx].astype(int)
        keep = np.ones(n, bool)
        keep[self.dense] = False
        self.sparse_cols = np.flatnonzero(keep)
        J = sp.csr_matrix((np.ones(len(self.jr)), (self.jr, self.jc)), shape=(m, n))
        Jk = J[:, self.sparse_cols]
        sup = (Jk.T @ Jk).tocsc()                       # every pair sharing a row: a superset
        sup.data[:] = 1.0
        groups = group_columns(sup)
        rng = np.random.default_rng(12345)
        hit = sp.csr_matrix((n, n))
        for p in range(points):
            x = nlp.random_guess(1000 + p)
            lam = rng.standard_normal(m)
            R, C, V = self._columns(x, lam, 1.0, groups, sup)
            big = np.abs(V) > threshold
            hit = hit + sp.csr_matrix((np.ones(big.sum()), (R[big], C[big])), shape=(n, n))
        hit = ((hit + hit.T) > 0).astype(float)
        low = sp.tril(hit).tocoo()
        self.rows, self.cols = low.row.astype(np.int64), low.col.astype(np.int64)
        Hk = hit.tocsc()[:, self.sparse_cols][self.sparse_cols, :]
        self.groups = group_columns(Hk.tocsc())
        self.Hk = Hk.tocsc()
        self.ngroups = int(self.groups.max()) + 1
        self.time = 0.0
        self.calls = 0
        # where each lower entry (i >= j) is read: column j's group (both sparse), or a dense column
        pos = -np.ones(n, int)
        pos[self.sparse_cols] = np.arange(len(self.sparse_cols))
        dpos = -np.ones(n, int)
        dpos[self.dense] = np.arange(len(self.dense))
        self._entry = (pos, dpos)

    def _gradL(self, x, lam, sigma):
        nlp = self.nlp
        J = sp.csr_matrix((nlp.jacobian(x), (self.jr, self.jc)), shape=(self.m, self.n))
        return sigma * nlp.gradient(x) + J.T @ lam

    def _columns(self, x, lam, sigma, groups, pattern):
        """(rows, cols, values) of H's columns: sparse columns by groups over ``pattern`` (over the
        sparse columns), dense columns one by one."""
        out_r, out_c, out_v = [], [], []
        sc = self.sparse_cols
        for gi in range(int(groups.max()) + 1):
            js = np.flatnonzero(groups == gi)
            cols = sc[js]
            h = self.step * np.maximum(1.0, np.abs(x[cols]))
            d = np.zeros(self.n)
            d[cols] = h
            diff = self._gradL(x + d, lam, sigma) - self._gradL(x - d, lam, sigma)
            for j, col, hj in zip(js, cols, h):
                rr = sc[pattern.indices[pattern.indptr[j]:pattern.indptr[j + 1]]]
                out_r.append(rr); out_c.append(np.full(len(rr), col)); out_v.append(diff[rr] / (2 * hj))
        for col in self.dense:
            hj = self.step * max(1.0, abs(x[col]))
            d = np.zeros(self.n)
            d[col] = hj
            diff = (self._gradL(x + d, lam, sigma) - self._gradL(x - d, lam, sigma)) / (2 * hj)
            nz = np.flatnonzero(diff)
            out_r.append(nz); out_c.append(np.full(len(nz), col)); out_v.append(diff[nz])
        return np.concatenate(out_r), np.concatenate(out_c), np.concatenate(out_v)

    def structure(self):
        return self.rows, self.cols

    def values(self, x, lam, sigma):
        t = time.perf_counter()
        x = np.asarray(x, float)
        R, C, V = self._columns(x, np.asarray(lam, float), float(sigma), self.groups, self.Hk)
        # columns' values in a dict keyed by (row, col); lower entries read from their sparse
        # column, entries in a dense row from the dense column (symmetry)
        key = R * self.n + C
        lookup = dict(zip(key.tolist(), V.tolist()))
        r, c = self.rows, self.cols
        dense_row = np.isin(r, self.dense) & ~np.isin(c, self.dense)
        k = np.where(dense_row, c * self.n + r, r * self.n + c)
        out = np.array([lookup.get(int(kk), 0.0) for kk in k])
        self.time += time.perf_counter() - t
        self.calls += 1
        return out


def _newton_callbacks():
    """amber_opt.ipopt._Callbacks with a Hessian (the instrument above), one per NLP."""
    import amber_opt.ipopt as ip

    class WithHessian(ip._Callbacks):
        instruments = []

        def __init__(self, nlp, progress=None):
            super().__init__(nlp, progress)
            self.H = FDLagrangianHessian(nlp)
            WithHessian.instruments.append(self.H)

        def hessianstructure(self):
            return self.H.structure()

        def hessian(self, x, lagrange, obj_factor):
            return self._wrap(lambda x_: self.H.values(x_, lagrange, obj_factor), x, np.zeros(len(self.H.rows)))

    return WithHessian


def one(seed: int, newton: bool, opts: dict, max_iter, init=None, settings=None) -> str:
    import amber_opt.ipopt as ip
    from amber_opt import Flat, GaitResult, solve_gait, verify
    guess = GaitResult.load(init) if init else None
    saved = ip._Callbacks
    cls = None
    if newton:
        cls = _newton_callbacks()
        ip._Callbacks = cls
    try:
        with tempfile.TemporaryDirectory() as d:
            log = Path(d) / "ipopt.txt"
            o = dict(dict(output_file=str(log), file_print_level=5), **opts)
            if newton:
                o["hessian_approximation"] = "exact"
            if max_iter is not None:
                o["max_iter"] = max_iter
            t0 = time.perf_counter()

            def progress(it, obj, inf_pr, inf_du):
                if it % 25 == 0:
                    print(f"  seed {seed} {'exact' if newton else 'L-BFGS'}: iteration {it}, {time.perf_counter() - t0:.0f} s, "
                          f"objective {obj:.4g}, inf_pr {inf_pr:.1e}", file=sys.stderr, flush=True)
            g = solve_gait(Flat(), seed=seed, ipopt_options=o, progress=progress, initial_guess=guess,
                           **(settings or {}))
            wall = time.perf_counter() - t0
            txt = log.read_text()
    finally:
        ip._Callbacks = saved
    fac = re.findall(r"INFO\(9\)\) = (\d+)", txt)
    fac = f"{int(fac[0]):,}" if fac else "?"
    th = sum(h.time for h in cls.instruments) if cls else 0.0
    ng = cls.instruments[0].ngroups if cls else 0
    hnz = len(cls.instruments[0].rows) if cls else 0
    motion = f"{g.cot_variants['motion']:.4f}" if g.success else "-"
    ok = verify(g).ok if g.success else None
    mode = f"exact H ({hnz} lower nonzeros, {ng} groups)" if newton else "L-BFGS (default)"
    start = f"from {Path(init).name}" if init else f"seed {seed:3d}"
    return (f"{start} {mode:<42} {g.status:<28} it {g.iterations:5d} (restoration "
            f"{g.stats.get('restoration_iterations')}, regularized {g.stats.get('regularized_iterations')}), "
            f"factor doubles {fac}; wall {wall:.1f} s, Hessian callback {th:.1f} s, rest {wall - th:.1f} s; "
            f"COT of the motion {motion}, verified {ok}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, nargs="*", default=[0])
    p.add_argument("--ipopt", nargs="*", default=[], help="IPOPT options key=value over the defaults")
    p.add_argument("--no-lbfgs", action="store_true", help="only the Newton solve of each seed")
    p.add_argument("--max-iter", type=int, default=None)
    p.add_argument("--init", default=None, help="start from this gait file (a warm start) instead of the seeds")
    p.add_argument("--set", nargs="*", default=[], help="NLP settings key=value (e.g. speed=0.6)")
    a = p.parse_args(argv)
    print(header(), flush=True)
    opts, settings = parse_kv(a.ipopt), parse_kv(a.set)
    for s in ([0] if a.init else a.seeds):
        for newton in ([True] if a.no_lbfgs else [False, True]):
            print(one(s, newton, opts, a.max_iter, a.init, settings), flush=True)


if __name__ == "__main__":
    main()
