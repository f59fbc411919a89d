"""The hybrid NLP: FD-checked Jacobian (values and pattern), modes by bounds, rank."""
import numpy as np
import pytest
import scipy.sparse as sp

from amber_opt import Flat, GaitNLP, Ramp, Stairs
from amber_opt.hybrid import ACTIVE, GUARD, INACTIVE, forefoot_walking
from amber_opt.nlp.settings import HIP_SPEED_MIN
from fd import FD_TOL, jac_fd, step

SMALL = (3, 3, 3, 3)


@pytest.fixture(scope="module")
def small():
    return GaitNLP(Flat(), nodes=SMALL)


def dense_jac(nlp, x):
    """The full Jacobian of every block row (bounded or not)."""
    r, c = nlp.jacobianstructure_all()
    return sp.coo_matrix((nlp.jacobian_all(x), (r, c)), shape=(nlp.m_all, nlp.n)).toarray()


def check_jacobian(nlp, x, cols=None):
    A = dense_jac(nlp, x)
    cols = np.arange(nlp.n) if cols is None else cols
    h = step(x)
    D = np.zeros((nlp.m_all, len(cols)))
    for j, i in enumerate(cols):
        e = np.zeros(nlp.n); e[i] = h[i]
        D[:, j] = (nlp.constraints_all(x + e) - nlp.constraints_all(x - e)) / (2 * e[i])
    r, c = nlp.jacobianstructure_all()
    pat = np.zeros((nlp.m_all, nlp.n), bool); pat[r, c] = True
    rowscale = np.maximum(1.0, np.abs(A).max(axis=1))[:, None]
    err = np.abs(A[:, cols] - D) / rowscale
    # per block, so a failure names the equation
    for blk in nlp.blocks:
        o0, o1 = nlp.row_offsets[blk.name]
        if o1 > o0:
            assert err[o0:o1].max() < FD_TOL, f"{blk.name} ({blk.equation}): FD error {err[o0:o1].max():.2e}"
    outside = np.abs(D[~pat[:, cols]]) / np.broadcast_to(rowscale, (nlp.m_all, len(cols)))[~pat[:, cols]]
    assert outside.size == 0 or outside.max() < FD_TOL, f"FD nonzero outside the pattern: {outside.max():.2e}"
    # what IPOPT sees is the bounded subset, consistently
    r2, c2 = nlp.jacobianstructure()
    B = sp.coo_matrix((nlp.jacobian(x), (r2, c2)), shape=(nlp.m, nlp.n)).toarray()
    cl, cu = nlp.bounds_all()
    keep = np.isfinite(cl) | np.isfinite(cu)
    assert np.array_equal(B, A[keep]) and np.array_equal(nlp.constraints(x), nlp.constraints_all(x)[keep])


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("kind", ["uniform", "rand"])
def test_jacobian_fd_small(small, seed, kind):
    check_jacobian(small, small.random_guess(seed, kind))


@pytest.mark.parametrize("seed", [0, 1])
def test_gradient_fd(small, seed):
    x = small.random_guess(seed, "uniform")
    g = small.gradient(x)
    gd = jac_fd(lambda z: np.array([small.objective(z)]), x)[0]
    assert np.abs(g - gd).max() < 1e-7 * max(1, np.abs(gd).max())


def test_jacobian_fd_paper_size_sampled():
    nlp = GaitNLP(Flat(), nodes=(21, 21, 21, 5))
    x = nlp.random_guess(3, "uniform")
    rng = np.random.default_rng(0)
    cols = np.unique(np.r_[rng.choice(nlp.n, 150, replace=False), nlp.layout.dt_idx, nlp.layout.d_idx,
                           [i for imp in nlp.layout.imp_idx for ij in imp.values() for i in ij]])
    check_jacobian(nlp, x, cols)


def test_jacobian_fd_literal_and_ramp():
    for nlp in (GaitNLP(Flat(), nodes=SMALL, transcription="literal"), GaitNLP(Ramp(0.2), nodes=SMALL),
                GaitNLP(Flat(), nodes=SMALL, power="abs"), GaitNLP(Flat(), nodes=SMALL, transcription="endpoint"),
                GaitNLP(Flat(), nodes=SMALL, midpoint_samples=5)):
        check_jacobian(nlp, nlp.random_guess(5, "uniform"))


@pytest.mark.parametrize("kw", [dict(power_subintervals=4), dict(power_subintervals=6, power="abs"),
                                dict(power_subintervals=4, dynamics_between_nodes=0.0),
                                dict(power_subintervals=4, velocity_defect_max=0.1)])
@pytest.mark.parametrize("terrain", [Flat(), Ramp(0.2)])
def test_jacobian_fd_between_node_rows(kw, terrain):
    """The rows on the motion between the nodes (power, dynamics, velocity defect) against central
    differences at seeded random points, and the cost's gradient with its between-node slacks."""
    nlp = GaitNLP(terrain, nodes=(3, 5, 3, 3), **kw)
    for seed in (0, 1):
        x = nlp.random_guess(seed, "uniform")
        check_jacobian(nlp, x)
        gd = jac_fd(lambda z: np.array([nlp.objective(z)]), x)[0]
        assert np.abs(nlp.gradient(x) - gd).max() < 1e-7 * max(1, np.abs(gd).max())


def test_between_node_rows_are_the_motion(gait):
    """The NLP's between-node dynamics and power rows, evaluated at a gait, equal what
    amber_opt.motion computes from the trajectories alone (one code path checks the other)."""
    import pinocchio as pin
    from amber_opt.hermite_simpson import between_node_power, hermite, hermite_rate, quadratic_weights
    from amber_opt.motion import intervals
    nlp = GaitNLP(Flat(), nodes=gait.nodes, power_subintervals=4, dynamics_between_nodes=1.0)
    from amber_opt.nlp.guess import guess_from_gait
    L = nlp.layout
    # the gait's node values, and its between-node power slacks filled with p+ - p- = u v
    act = nlp.robot.actuated
    P = between_node_power(gait.u, gait.v[:, act], gait.a[:, act], gait.dt, gait.nodes, 4)   # (I, E, nu)
    x_new = guess_from_gait(nlp, gait)
    ib = L.interval_idx()
    x_new[ib[..., 0]], x_new[ib[..., 1]] = np.maximum(P, 0), np.maximum(-P, 0)
    g = nlp.constraints_all(x_new)
    o0, o1 = nlp.row_offsets["between_node_power"]
    assert np.abs(g[o0:o1]).max() < 1e-9
    o0, o1 = nlp.row_offsets["between_node_dynamics"]
    R = g[o0:o1].reshape(-1, 2, nlp.robot.nv)                     # (interval, point, coordinate)
    r = nlp.robot
    m, d = r.model, r.model.createData()
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    s = np.array([0.25, 0.75])
    wq = quadratic_weights(s)
    for i, (_, k0, km, k1) in enumerate(intervals(gait.nodes)):
        h = gait.t[k1] - gait.t[k0]
        Q = hermite(gait.q[k0], gait.v[k0], gait.q[k1], gait.v[k1], h, s)
        V = hermite(gait.v[k0], gait.a[k0], gait.v[k1], gait.a[k1], h, s)
        A = hermite_rate(gait.v[k0], gait.a[k0], gait.v[k1], gait.a[k1], h, s)
        for j in range(2):
            U = wq[0][j] * gait.u[k0] + wq[1][j] * gait.u[km] + wq[2][j] * gait.u[k1]
            F = wq[0][j] * gait.contact_forces[k0] + wq[1][j] * gait.contact_forces[km] + wq[2][j] * gait.contact_forces[k1]
            tau = pin.rnea(m, d, Q[j], V[j], A[j]).copy() - r.B @ U
            pin.computeJointJacobians(m, d, Q[j]); pin.updateFramePlacements(m, d)
            for c, fid in enumerate(r.contact_frame_ids):
                tau -= pin.getFrameJacobian(m, d, fid, LWA)[[0, 2]].T @ F[c]
            assert np.abs(tau - R[i, j]).max() < 1e-8 * max(1.0, np.abs(tau).max())


def test_pattern_fixed_and_unique(small):
    r, c = small.jacobianstructure()
    assert len(set(zip(r.tolist(), c.tolist()))) == len(r), "duplicate (row, col) pairs"
    # a second problem built from scratch has the same pattern (nothing depends on state)
    r2, c2 = GaitNLP(Flat(), nodes=small.nodes).jacobianstructure()
    assert np.array_equal(r, r2) and np.array_equal(c, c2)
    # every row IPOPT sees has an entry, and block row ranges tile the full rows
    assert np.array_equal(np.unique(r), np.arange(small.m))
    spans = sorted(small.row_offsets.values())
    assert spans[0][0] == 0 and spans[-1][1] == small.m_all
    assert all(a[1] == b[0] for a, b in zip(spans, spans[1:]))
    assert len(small.jacobian(small.random_guess(0))) == len(small.jacobian(small.random_guess(1))) == len(r)
    assert r.max() < small.m and c.max() < small.n
    ra, ca = small.jacobianstructure_all()
    assert len(set(zip(ra.tolist(), ca.tolist()))) == len(ra)


def test_ramp_zero_is_flat():
    a, b = GaitNLP(Flat(), nodes=SMALL), GaitNLP(Ramp(0.0), nodes=SMALL)
    x = a.random_guess(0, "uniform")
    assert np.array_equal(a.constraints(x), b.constraints(x))
    assert np.array_equal(a.jacobian(x), b.jacobian(x))
    assert np.array_equal(a.lb, b.lb) and np.array_equal(a.cl, b.cl)


@pytest.mark.parametrize("unbounded_velocity", ["bounded", "drop"])
def test_modes_by_bounds(unbounded_velocity):
    """Every domain encodes Eqs. 13-15 exactly as the sequence says."""
    nlp = GaitNLP(Flat(), nodes=(5, 5, 5, 3), transcription="literal", unbounded_velocity=unbounded_velocity)
    drop = unbounded_velocity == "drop"
    o_vel = nlp.row_offsets["contact_velocity"][0]
    L = nlp.layout
    lam = L.idx(L.sl_lam).reshape(L.N, 4, 3)
    gam = L.idx(L.sl_gam).reshape(L.N, 4, 2)
    o_phi = nlp.row_offsets["contact_distance"][0]
    expected = {0: {"l_heel", "l_toe"}, 1: {"l_toe"}, 2: {"r_heel", "l_toe"}, 3: {"r_heel", "r_toe", "l_toe"}}
    guards = {1: "r_heel", 2: "r_toe"}
    for g in range(L.N):
        n, k = L.node_domain[g], L.node_local[g]
        last = k == L.nodes[n] - 1
        for c, name in enumerate(nlp.robot.contact_frames):
            row = o_phi + g * 4 + c
            cl, cu = nlp.bounds_all()
            if name in expected[n]:
                assert nlp.modes[g, c] == ACTIVE
                assert np.all(nlp.lb[lam[g, c]] == 0) and np.all(nlp.ub[lam[g, c]] > 0)
                assert cl[row] == cu[row] == 0
                assert np.all(nlp.lb[gam[g, c]] == 0) and np.all(nlp.ub[gam[g, c]] == 0)
            elif last and guards.get(n) == name:
                assert nlp.modes[g, c] == GUARD
                assert np.all(nlp.lb[lam[g, c]] == 0) and np.all(nlp.ub[lam[g, c]] == 0)
                assert cl[row] == cu[row] == 0
                assert nlp.ub[gam[g, c, 1]] == 0 and nlp.lb[gam[g, c, 1]] < 0
                vrow = o_vel + 2 * (g * 4 + c)
                assert cl[vrow + 1] == cu[vrow + 1] == 0
                if drop:   # the tangential row only defines gamma_t (Eq. 15): not passed on
                    assert nlp.lb[gam[g, c, 0]] == nlp.ub[gam[g, c, 0]] == 0
                    assert cl[vrow] == -np.inf and cu[vrow] == np.inf
                else:
                    assert nlp.lb[gam[g, c, 0]] < 0 < nlp.ub[gam[g, c, 0]]
                    assert cl[vrow] == cu[vrow] == 0
            else:
                assert nlp.modes[g, c] == INACTIVE
                assert np.all(nlp.ub[lam[g, c]] == 0)
                assert cl[row] == 0 and cu[row] == np.inf
                vrow = o_vel + 2 * (g * 4 + c)
                if drop:   # Eq. 14: gamma unbounded, so its rows constrain nothing
                    assert np.all(nlp.lb[gam[g, c]] == 0) and np.all(nlp.ub[gam[g, c]] == 0)
                    assert np.all(cl[vrow:vrow + 2] == -np.inf) and np.all(cu[vrow:vrow + 2] == np.inf)
                else:
                    assert np.all(nlp.lb[gam[g, c]] < 0) and np.all(nlp.ub[gam[g, c]] > 0)
                    assert np.all(cl[vrow:vrow + 2] == 0) and np.all(cu[vrow:vrow + 2] == 0)


def test_same_rows_every_domain(small):
    """Generalized contact constraints: rows per node are identical in every domain."""
    L = small.layout
    assert small.blocks[1].rows == L.N * small.robot.nv
    for name in ("friction_cone", "contact_distance", "contact_velocity"):
        o0, o1 = small.row_offsets[name]
        assert (o1 - o0) % L.N == 0


def equality_rank(nlp, x):
    A = dense_jac(nlp, x)
    cl, cu = nlp.bounds_all()
    eq = cl == cu
    free = nlp.lb < nlp.ub
    E = A[np.ix_(eq, free)]
    E = E / np.maximum(1e-300, np.linalg.norm(E, axis=1))[:, None]
    s = np.linalg.svd(E, compute_uv=False)
    return E.shape[0], int(np.sum(s > 1e-9 * s[0])), s


def test_equality_full_row_rank_random_endpoint():
    nlp = GaitNLP(Flat(), nodes=(5, 5, 5, 3), transcription="endpoint")
    for seed in (0, 1):
        rows, rank, s = equality_rank(nlp, nlp.random_guess(seed, "uniform"))
        assert rank == rows, f"endpoint: rank {rank} < {rows} equality rows"


def test_literal_transcription_is_rank_deficient():
    """The literal Eq. 13 rows (position and velocity at every node) are
    dependent even at random points: first-node rows implied by the previous
    domain, flat-foot tangential rows. Kept as a setting to measure it."""
    nlp = GaitNLP(Flat(), nodes=(5, 5, 5, 3), transcription="literal")
    rows, rank, s = equality_rank(nlp, nlp.random_guess(0, "uniform"))
    assert rank < rows


def test_forefoot_sequence_builds():
    nlp = GaitNLP(Flat(), nodes=SMALL, sequence=forefoot_walking())
    check_jacobian(nlp, nlp.random_guess(0, "uniform"))


@pytest.mark.parametrize("nodes", [(21, 21, 21), (4, 21, 21, 5), (1, 3, 3, 3), "abc"])
def test_bad_nodes(nodes):
    with pytest.raises((ValueError, TypeError), match="nodes"):
        GaitNLP(Flat(), nodes=nodes)


def test_bad_settings():
    with pytest.raises(ValueError, match="frobnicate"):
        GaitNLP(Flat(), nodes=SMALL, frobnicate=1)
    with pytest.raises(ValueError, match="mu"):
        GaitNLP(Flat(), nodes=SMALL, mu=-1)
    with pytest.raises(ValueError, match="transcription"):
        GaitNLP(Flat(), nodes=SMALL, transcription="magic")
    with pytest.raises(TypeError, match="terrain"):
        GaitNLP("flat", nodes=SMALL)


def test_midpoint_samples_default_per_terrain():
    """None (the default): 9 samples per interval on stairs and their planar stand-in, 5 elsewhere; an explicit
    count applies on every terrain; a bad one is refused, naming the field."""
    def fr(nlp):
        return next(b for b in nlp.blocks if b.name == "midpoint_distance").fr
    assert len(fr(GaitNLP(Flat(), nodes=SMALL))) == 5 and len(fr(GaitNLP(Ramp(0.2), nodes=SMALL))) == 5
    st = GaitNLP(Stairs(-0.1), nodes=SMALL)
    assert np.allclose(fr(st), np.arange(1, 10) / 10)
    assert len(fr(GaitNLP(Stairs(-0.1).softened(), nodes=SMALL))) == 9       # the planar stand-in too
    assert len(fr(GaitNLP(Stairs(0.0), nodes=SMALL))) == 5                   # no steps: flat
    assert len(fr(GaitNLP(Stairs(-0.1), nodes=SMALL, midpoint_samples=5))) == 5
    assert len(fr(GaitNLP(Flat(), nodes=SMALL, midpoint_samples=9))) == 9
    for bad in (0, 2.5, True, "9"):
        with pytest.raises(ValueError, match="midpoint_samples"):
            GaitNLP(Stairs(-0.1), nodes=SMALL, midpoint_samples=bad)


def test_clearance_margin_moves_only_swinging_between_node_rows():
    """clearance_margin (default 0) becomes the lower bound of the between-node rows (midpoint and
    sole) of points inactive at both nodes of their interval; node rows and every other bound are
    untouched; bad values are refused, naming the field."""
    a = GaitNLP(Stairs(0.08), nodes=SMALL, clearance_margin=5e-4)
    b = GaitNLP(Stairs(0.08), nodes=SMALL)
    (la, ua), (lb, ub) = a.bounds_all(), b.bounds_all()
    assert np.array_equal(ua, ub)
    moved = np.nonzero(la != lb)[0]
    assert len(moved) and np.all(la[moved] == 5e-4) and np.all(lb[moved] == 0.0)
    mid = next(blk for blk in a.blocks if blk.name == "midpoint_distance")
    o0, o1 = a.row_offsets["midpoint_distance"]
    either = a.schedule.active_at_either(mid.pairs).ravel()
    in_mid = moved[(moved >= o0) & (moved < o1)] - o0
    assert np.array_equal(np.sort(in_mid), np.nonzero(~either)[0])
    s0, s1 = a.row_offsets["sole_clearance"]
    sole = next(blk for blk in a.blocks if blk.name == "sole_clearance")
    in_sole = moved[(moved >= s0) & (moved < s1)] - s0
    assert len(in_sole) and np.all(in_sole >= sole.node_rows)          # between nodes only
    assert len(moved) == len(in_mid) + len(in_sole)
    for bad in (-1e-3, 0.1, True, "1", None):
        with pytest.raises(ValueError, match="clearance_margin"):
            GaitNLP(Stairs(0.08), nodes=SMALL, clearance_margin=bad)


def test_unpack_and_guess(small):
    x = small.random_guess(7)
    assert np.all(x >= small.lb) and np.all(x <= small.ub)
    assert np.array_equal(x, small.random_guess(7))
    U = small.unpack(x)
    assert len(U) == 4 and U[0]["q"].shape == (3, 9) and U[0]["lam"].shape == (3, 4, 3)
    assert U[0]["dt"] == x[small.layout.dt_idx[0]]
    with pytest.raises(ValueError, match="x"):
        small.unpack(x[:-1])


def test_summary(small):
    s = small.summary()
    assert s["variables"] == small.n and s["free_variables"] < small.n
    assert s["equality"] + s["inequality"] == s["constraints"]
    assert sum(s["rows_per_block"].values()) == small.m_all
    assert sum(s["rows_per_block_bounded"].values()) == small.m


def test_band_between_nodes_bounds_only_pairs_active_at_both_nodes():
    """The setting adds an upper bound +band to the between-node rows of points active at both
    nodes of a pair, and changes nothing else."""
    a = GaitNLP(Flat(), nodes=SMALL, stance_rows_between_nodes=True)
    b = GaitNLP(Flat(), nodes=SMALL, band_between_nodes=True)
    o0, o1 = a.row_offsets["midpoint_distance"]
    (cla, cua), (clb, cub) = a.bounds_all(), b.bounds_all()
    mid = next(blk for blk in a.blocks if blk.name == "midpoint_distance")
    A = a.schedule.active
    both = (A[mid.pairs[:, 0]] & A[mid.pairs[:, 1]]).ravel()
    assert both.any() and not both.all()
    assert np.all(cub[o0:o1][both] == a.settings.band_position) and np.all(np.isinf(cua[o0:o1][both]))
    assert np.array_equal(cua[o0:o1][~both], cub[o0:o1][~both]) and np.array_equal(cla, clb)
    assert np.array_equal(np.delete(cua, np.arange(o0, o1)), np.delete(cub, np.arange(o0, o1)))


def test_stance_rows_between_nodes_off_leaves_only_those_rows_unbounded():
    """Default: between-node rows of a point active at both nodes have no bound (IPOPT never sees
    them); every other row keeps its bounds."""
    a = GaitNLP(Flat(), nodes=SMALL)
    b = GaitNLP(Flat(), nodes=SMALL, stance_rows_between_nodes=True)
    o0, o1 = a.row_offsets["midpoint_distance"]
    mid = next(blk for blk in a.blocks if blk.name == "midpoint_distance")
    A = a.schedule.active
    both = (A[mid.pairs[:, 0]] & A[mid.pairs[:, 1]]).ravel()
    (cla, cua), (clb, cub) = a.bounds_all(), b.bounds_all()
    assert np.isinf(cla[o0:o1][both]).all() and (clb[o0:o1][both] == -b.settings.band_position).all()
    assert np.array_equal(np.delete(cla, np.arange(o0, o1)[both]), np.delete(clb, np.arange(o0, o1)[both]))
    assert np.array_equal(cua, cub) and b.m - a.m == int(both.sum())


def test_walking_margins_are_bounds_only():
    """torque_headroom shrinks the torque bounds (at and between the nodes) and the power-slack
    bounds by its share; touchdown_speed bounds gamma_n of a striking point at its guard node from
    below; neither adds a row or moves any other bound."""
    base = GaitNLP(Flat(), nodes=SMALL)
    m = GaitNLP(Flat(), nodes=SMALL, torque_headroom=0.2, touchdown_speed=0.3)
    L = base.layout
    u = L.idx(L.sl_u)
    assert np.allclose(m.ub[u], 0.8 * base.ub[u]) and np.allclose(m.lb[u], 0.8 * base.lb[u])
    assert np.allclose(m.umax, 0.8 * base.umax) and np.allclose(base.umax, 71.5)
    s = np.r_[L.idx(L.sl_s).ravel(), L.interval_idx().ravel()]
    assert np.allclose(m.ub[s], 0.8 * base.ub[s])
    gam = L.idx(L.sl_gam).reshape(L.N, L.nc, 2)
    guard = base.modes == GUARD
    assert guard.sum() == 2    # the heel strike and the toe strike
    assert np.all(m.lb[gam[guard][:, 1]] == -0.3) and np.all(m.ub[gam[guard][:, 1]] == 0.0)
    assert np.all(base.lb[gam[guard][:, 1]] == -base.settings.gamma_max)
    other = np.ones(L.n, bool); other[u] = other[s] = False; other[gam[guard][:, 1]] = False
    assert np.array_equal(m.lb[other], base.lb[other]) and np.array_equal(m.ub[other], base.ub[other])
    t0, t1 = base.row_offsets["between_node_torque"]
    tq = np.zeros(base.m_all, bool); tq[t0:t1] = True
    (cl, cu), (bl, bu) = m.bounds_all(), base.bounds_all()
    assert np.allclose(cl[tq], 0.8 * bl[tq]) and np.allclose(cu[tq], 0.8 * bu[tq])
    assert m.m == base.m and np.array_equal(cl[~tq], bl[~tq]) and np.array_equal(cu[~tq], bu[~tq])
    for bad in (dict(torque_headroom=1.0), dict(torque_headroom=-0.1), dict(touchdown_speed=0.0)):
        with pytest.raises(ValueError, match=next(iter(bad))):
            GaitNLP(Flat(), nodes=SMALL, **bad)


def test_normal_force_min_bounds_active_normal_forces_only():
    """normal_force_min raises lambda_n's lower bound at active points (a share of m g) and
    nothing else: inactive and guard points keep lambda = 0, tangential parts keep theirs."""
    base = GaitNLP(Flat(), nodes=SMALL)
    m = GaitNLP(Flat(), nodes=SMALL, normal_force_min=0.1)
    L = base.layout
    lam = L.idx(L.sl_lam).reshape(L.N, L.nc, 3)
    act = base.modes == "active"
    assert act.sum() > 0
    assert np.allclose(m.lb[lam[act][:, 0]], 0.1 * base.robot.weight)
    assert np.all(m.ub[lam[~act]] == 0.0) and np.all(m.lb[lam[~act]] == 0.0)
    other = np.ones(L.n, bool); other[lam[act][:, 0]] = False
    assert np.array_equal(m.lb[other], base.lb[other]) and np.array_equal(m.ub, base.ub)
    for bad in (-0.1, 0.5, True):
        with pytest.raises(ValueError, match="normal_force_min"):
            GaitNLP(Flat(), nodes=SMALL, normal_force_min=bad)


def test_swing_clearance_bounds_the_mid_swing_distance_rows_only():
    """swing_clearance raises the lower bound of the distance rows of the swinging foot's points
    (their foot has no active point) in the middle third of the swing, and no other bound."""
    from amber_opt.nlp.schedule import swing_middle
    base = GaitNLP(Flat(), nodes=SMALL)
    m = GaitNLP(Flat(), nodes=SMALL, swing_clearance=0.03)
    mid = m.schedule.swing_mid
    assert mid.any() and not np.any(mid & (m.modes != "inactive"))
    r = m.robot
    for c in range(r.nc):  # every marked node: no point of that foot is active
        foot = [k for k in range(r.nc) if r.contact_body[k] == r.contact_body[c]]
        assert not np.any(m.modes[mid[:, c]][:, foot] == "active")
    a, z = m.row_offsets["contact_distance"]
    cl_m, cl_b = m.bounds_all()[0], base.bounds_all()[0]
    changed = np.nonzero(cl_m != cl_b)[0]
    assert np.all((changed >= a) & (changed < z)) and np.all(cl_m[changed] == 0.03)
    assert len(changed) == mid.sum()
    # a run of 9 free nodes (global 2-10): its middle third is global nodes 5-7
    modes = np.array([["active"]] * 2 + [["inactive"]] * 9 + [["active"]] * 2, dtype=object)
    assert np.nonzero(swing_middle(modes, (0,))[:, 0])[0].tolist() == [5, 6, 7]
    for bad in (-0.01, 0.3, True):
        with pytest.raises(ValueError, match="swing_clearance"):
            GaitNLP(Flat(), nodes=SMALL, swing_clearance=bad)


def test_swing_window_widens_where_swing_clearance_holds():
    """swing_window sets the shares of each swing under swing_clearance: (0, 1) the whole run of
    free nodes, (0.2, 0.8) of 10 free nodes its nodes 2-7; the default is the middle third;
    bad windows are named."""
    from amber_opt.nlp.schedule import swing_middle
    modes = np.array([["active"]] * 2 + [["inactive"]] * 10 + [["active"]] * 2, dtype=object)
    def where(w):
        return np.nonzero(swing_middle(modes, (0,), w)[:, 0])[0].tolist()
    assert where((0.0, 1.0)) == list(range(2, 12))
    assert where((0.2, 0.8)) == list(range(4, 10))
    assert where((1 / 3, 2 / 3)) == np.nonzero(swing_middle(modes, (0,))[:, 0])[0].tolist() == [5, 6, 7, 8]
    mid = GaitNLP(Flat(), nodes=SMALL, swing_clearance=0.03).schedule.swing_mid
    wide = GaitNLP(Flat(), nodes=SMALL, swing_clearance=0.03, swing_window=(0.1, 0.9)).schedule.swing_mid
    assert np.all(wide[mid]) and wide.sum() > mid.sum()
    for bad in ((0.5, 0.5), (-0.1, 0.5), (0.2, 1.1), (0.1,), "ab", None):
        with pytest.raises(ValueError, match="swing_window"):
            GaitNLP(Flat(), nodes=SMALL, swing_window=bad)


def test_hip_speed_min_bounds_the_hip_speed_only():
    """hip_speed_min raises the lower bound of the hip's vx at every node and nothing else;
    a value outside (-base_speed, base_speed) is refused, naming the field."""
    base = GaitNLP(Flat(), nodes=SMALL, hip_speed_min=None)
    m = GaitNLP(Flat(), nodes=SMALL, hip_speed_min=0.2)
    default = GaitNLP(Flat(), nodes=SMALL)  # the margin is on by default: HIP_SPEED_MIN
    L = base.layout
    vx = L.idx(L.sl_v)[:, 0]
    assert np.all(m.lb[vx] == 0.2) and np.all(base.lb[vx] == -base.settings.base_speed)
    assert HIP_SPEED_MIN == 0.3 and np.all(default.lb[vx] == HIP_SPEED_MIN)
    other = np.ones(L.n, bool); other[vx] = False
    assert np.array_equal(m.lb[other], base.lb[other]) and np.array_equal(m.ub, base.ub)
    assert m.m == base.m
    for bad in (3.0, -3.0, float("nan"), True):
        with pytest.raises(ValueError, match="hip_speed_min"):
            GaitNLP(Flat(), nodes=SMALL, hip_speed_min=bad)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_impact_loss_cost_gradient_fd(seed):
    """cost_impacts=True: the strikes' kinetic-energy loss in the cost; its value is the energy
    balance at the impact nodes (checked against M from CRBA directly) and its gradient (analytic,
    from RNEA derivatives) matches central differences at random points."""
    import pinocchio as pin
    nlp = GaitNLP(Flat(), nodes=SMALL, cost_impacts=True)
    base = GaitNLP(Flat(), nodes=SMALL)
    x = nlp.random_guess(seed, "uniform")
    L, imp = nlp.layout, nlp.cost.impacts
    assert len(imp.pairs) == 2                      # heel strike, toe strike
    X = L.node_view(x)
    ke = 0.0
    for pre, post in imp.pairs:
        for g, sgn in ((pre, 1), (post, -1)):
            M = pin.crba(nlp.robot.model, nlp.robot.model.createData(), X[g, L.sl_q])
            M = np.triu(M) + np.triu(M, 1).T
            ke += sgn * 0.5 * X[g, L.sl_v] @ M @ X[g, L.sl_v]
    mgd = nlp.robot.weight * x[L.d_idx]
    assert nlp.objective(x) == pytest.approx(base.objective(x) + ke / mgd, rel=1e-12)
    g = nlp.gradient(x)
    gd = jac_fd(lambda z: np.array([nlp.objective(z)]), x)[0]
    assert np.abs(g - gd).max() < 1e-7 * max(1, np.abs(gd).max())


def test_slip_band_jacobian_fd_and_bounds():
    """ContactSlip (slip_band): FD-checked Jacobian and pattern on flat and stairs, bounded only where a
    point is active (not at a domain's first node), on by default, absent with None, bad values refused."""
    for ter in (Flat(), Stairs(0.08, 0.5)):
        nlp = GaitNLP(ter, nodes=SMALL, slip_band=1e-4)
        for seed in (0, 1, 2):
            check_jacobian(nlp, nlp.random_guess(seed, "uniform"))
    nlp = GaitNLP(Flat(), nodes=SMALL, slip_band=2e-4)
    o0, o1 = nlp.row_offsets["contact_slip"]
    cl, cu = nlp.bounds_all()
    lo, hi = cl[o0:o1].reshape(nlp.layout.N, nlp.layout.nc), cu[o0:o1].reshape(nlp.layout.N, nlp.layout.nc)
    act = nlp.schedule.active.copy()
    firsts = [nodes[0] for nodes in nlp.layout.domain_nodes]
    act[firsts] = False
    assert act.any() and (~act).any()
    assert np.all(lo[act] == -2e-4) and np.all(hi[act] == 2e-4)
    assert np.all(np.isinf(lo[~act])) and np.all(np.isinf(hi[~act]))
    # the row is the tangential displacement from the domain's first node
    x = nlp.random_guess(3, "uniform")
    q = np.concatenate([d["q"] for d in nlp.unpack(x)])
    P = np.array([nlp.robot.contact_positions(qk) for qk in q]) @ nlp.t
    g, c = nlp.layout.domain_nodes[1][2], 1
    row = nlp.constraints_all(x)[o0 + g * nlp.layout.nc + c]
    assert abs(row - (P[g, c] - P[nlp.layout.domain_nodes[1][0], c])) < 1e-12
    assert "contact_slip" in GaitNLP(Flat(), nodes=SMALL).row_offsets          # the default
    assert "contact_slip" not in GaitNLP(Flat(), nodes=SMALL, slip_band=None).row_offsets
    for bad in (0.0, -1e-4, 0.02, True, "1e-4"):
        with pytest.raises(ValueError, match="slip_band"):
            GaitNLP(Flat(), nodes=SMALL, slip_band=bad)


def test_speed_row_jacobian_fd_bounds_and_value():
    """Speed (speed, speed_tol): one row d / T, FD-checked; its bounds are the band; it is the
    gait's average speed; absent by default; bad values refused by name."""
    for ter in (Flat(), Ramp(0.1)):
        nlp = GaitNLP(ter, nodes=SMALL, speed=0.6, speed_tol=0.05)
        for seed in (0, 1):
            check_jacobian(nlp, nlp.random_guess(seed, "uniform"))
    nlp = GaitNLP(Flat(), nodes=(3, 5, 3, 3), speed=0.7)
    o0, o1 = nlp.row_offsets["speed"]
    assert o1 - o0 == 1
    cl, cu = nlp.bounds_all()
    assert cl[o0] == cu[o0] == 0.7                                              # an equality at tol 0
    x = nlp.random_guess(2, "uniform")
    D = nlp.unpack(x)
    T = sum(d["dt"] * (d["q"].shape[0] - 1) / 2 for d in D)
    assert abs(nlp.constraints_all(x)[o0] - D[0]["d"] / T) < 1e-12
    assert "speed" not in GaitNLP(Flat(), nodes=SMALL).row_offsets
    lo, hi = GaitNLP(Flat(), nodes=SMALL, speed=0.6, speed_tol=0.1).bounds_all()
    assert lo[-1] == pytest.approx(0.5) and hi[-1] == pytest.approx(0.7)
    for kw, name in ((dict(speed=0.0), "speed"), (dict(speed=-0.5), "speed"), (dict(speed="1"), "speed"),
                     (dict(speed=4.0), "speed"), (dict(speed=0.5, speed_tol=0.5), "speed_tol"),
                     (dict(speed=0.5, speed_tol=-0.1), "speed_tol")):
        with pytest.raises(ValueError, match=f"^{name}:"):
            GaitNLP(Flat(), nodes=SMALL, **kw)
