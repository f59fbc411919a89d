"""solve_gait: the contract, verify(), failure paths and bad input (tiny node counts)."""
import dataclasses
import numpy as np
import pytest

from amber_opt import Flat, GaitNLP, GaitResult, Ramp, solve_gait, verify
from amber_opt.terrain import Flat as _Flat

TINY = (5, 5, 5, 3)      # failure paths and bad input
from conftest import FIXTURE_NODES as SMALL   # node counts of the shared gait fixture
# a solve started at the converged fixture gait: a small barrier and bound push keep IPOPT near it
# (21-32 iterations against 141 with the defaults, measured)
FAST = dict(max_wall_time=120.0, mu_init=1e-4, bound_push=1e-6, bound_frac=1e-6)


def test_contract_fields(gait):
    M = sum(SMALL)
    assert gait.q.shape == (M, 9) and gait.v.shape == (M, 9) and gait.a.shape == (M, 9)
    assert gait.u.shape == (M, 6) and gait.contact_forces.shape == (M, 4, 2)
    assert gait.t.shape == (M,) and list(np.unique(gait.domain)) == [1, 2, 3, 4]
    assert gait.status == "Solve_Succeeded" and gait.status_code == 0
    assert gait.iterations > 0 and gait.solve_time > 0 and gait.max_violation < 1e-6
    assert gait.dt.shape == (4,) and gait.nodes == SMALL and gait.total_mass == pytest.approx(33.4)
    assert gait.step_time == pytest.approx(gait.t[-1] - gait.t[0])
    assert gait.speed == pytest.approx(gait.step_length / gait.step_time)
    assert gait.cot > 0 and gait.seed is not None and isinstance(gait.terrain, _Flat)
    # a domain's first node shares the previous domain's last time; even spacing inside
    starts = np.r_[0, np.cumsum(SMALL)]
    for n in range(1, 4):
        assert gait.t[starts[n]] == pytest.approx(gait.t[starts[n] - 1])
    for n in range(4):
        assert np.allclose(np.diff(gait.t[starts[n]:starts[n + 1]]), gait.dt[n] / 2)
    assert "COT" in gait.summary()


def test_verify_solved_gait(gait):
    rep = verify(gait)
    assert rep.ok, str(rep)
    assert rep["dynamics residual"].value < 1e-6


def test_verify_catches_broken_gait(gait):
    import copy
    bad = copy.deepcopy(gait)
    bad.u[:] = 0.0
    rep = verify(bad)
    assert not rep["dynamics residual"].passed and not rep.ok


def test_save_load_roundtrip(gait, tmp_path):
    p = gait.save(tmp_path / "g.npz")
    h = GaitResult.load(p)
    for k in ("x", "q", "v", "a", "u", "t", "contact_forces", "domain", "dt"):
        assert np.array_equal(getattr(h, k), getattr(gait, k)), k
    assert h.cot == gait.cot and h.status == gait.status and h.terrain == gait.terrain and h.nodes == gait.nodes
    with pytest.raises(FileNotFoundError, match="path"):
        GaitResult.load(tmp_path / "missing.npz")


@pytest.mark.slow
def test_warm_start(gait):
    """A warm start from a converged gait converges to a gait that verifies. (Neither in fewer
    iterations than the cold solve nor at the same gait: IPOPT starts without the multipliers and
    with a fresh L-BFGS memory, and from a converged gait it walks to another one, cheaper or
    dearer: benchmarks/README.md, "Warm starts".)"""
    g2 = solve_gait(Flat(), nodes=SMALL, initial_guess=gait, ipopt_options=FAST)
    assert g2.success and verify(g2).ok
    g3 = solve_gait(Flat(), nodes=SMALL, initial_guess=gait.x, ipopt_options=dict(max_iter=3))
    assert g3.seed is None


@pytest.mark.slow
def test_warm_start_of_the_same_nlp_keeps_the_multipliers(gait, tmp_path):
    """A gait keeps IPOPT's multipliers (in its file too); a warm start of the very same NLP
    starts from them and ends no dearer (from the point alone, 2 of 4 flat seeds ended 18-32 %
    dearer: benchmarks/README.md, "Warm starts"); one of another NLP (a ramp) starts from the
    point alone."""
    back = GaitResult.load(gait.save(tmp_path / "g.npz"))
    assert back.mult_g is not None and np.array_equal(back.mult_g, gait.mult_g)
    assert back.mult_x_L.shape == back.mult_x_U.shape == gait.x.shape
    g2 = solve_gait(Flat(), nodes=SMALL, initial_guess=back)
    assert g2.stats["warm_multipliers"] is True and g2.success
    assert g2.cot_motion <= 1.01 * gait.cot_motion
    g3 = solve_gait(Ramp(0.02), nodes=SMALL, initial_guess=back, ipopt_options=dict(max_iter=2))
    assert g3.stats["warm_multipliers"] is False
    # a gait solved before a setting existed (absent from its record) is of the same NLP at its default
    old = dataclasses.replace(back, settings={k: v for k, v in back.settings.items() if k != "swing_window"})
    g4 = solve_gait(Flat(), nodes=SMALL, initial_guess=old, ipopt_options=dict(max_iter=2))
    assert g4.stats["warm_multipliers"] is True
    g5 = solve_gait(Flat(), nodes=SMALL, initial_guess=old, swing_window=(0.1, 0.9), ipopt_options=dict(max_iter=2))
    assert g5.stats["warm_multipliers"] is False


def test_rank_at_converged_point(gait):
    """Full row rank of the equality Jacobian (free columns) at a feasible point."""
    import scipy.sparse as sp
    nlp = GaitNLP(Flat(), nodes=SMALL)
    r, c = nlp.jacobianstructure()
    A = sp.coo_matrix((nlp.jacobian(gait.x), (r, c)), shape=(nlp.m, nlp.n)).toarray()  # bounded rows
    E = A[np.ix_(nlp.cl == nlp.cu, nlp.lb < nlp.ub)]
    E /= np.linalg.norm(E, axis=1)[:, None]
    s = np.linalg.svd(E, compute_uv=False)
    assert s[-1] > 1e-8 * s[0], f"smallest singular value {s[-1]:.2e}"


def test_failure_is_a_result():
    g = solve_gait(Flat(), seed=0, nodes=TINY, ipopt_options=dict(max_iter=5))
    assert not g.success and g.status == "Maximum_Iterations_Exceeded" and g.status_code == -1
    assert g.x.shape == (GaitNLP(Flat(), nodes=TINY).n,)


@pytest.mark.slow
def test_keyboard_interrupt_returns_iterate():
    def progress(it, *args):
        if it >= 3:
            raise KeyboardInterrupt
    g = solve_gait(Flat(), seed=0, nodes=TINY, progress=progress)
    assert not g.success and g.status == "Interrupted" and g.iterations >= 3


class _Exploding(_Flat):
    def distance(self, px, pz):
        raise ZeroDivisionError("boom in the terrain")

    def __repr__(self):
        return "_Exploding()"


def test_callback_exception_surfaces():
    with pytest.raises(RuntimeError, match="boom in the terrain"):
        solve_gait(_Exploding(), seed=0, nodes=TINY)


@pytest.mark.parametrize("kw, exc, word", [
    (dict(terrain="flat"), TypeError, "terrain"),
    (dict(nodes=(4, 5, 5, 3)), ValueError, "nodes"),
    (dict(nodes=(5, 5, 5)), ValueError, "nodes"),
    (dict(initial_guess=np.zeros(3)), ValueError, "initial_guess"),
    (dict(ipopt_options={"no_such_option": 1}), ValueError, "ipopt_options"),
    (dict(mu=0), ValueError, "mu"),
    (dict(seed="x"), TypeError, "seed"),
    (dict(seed=-1), ValueError, "seed: expected an integer >= 0"),
    (dict(nodes=(99999, 9, 9, 3)), ValueError, "nodes: at most"),
    (dict(initial_guess="flat.npz"), TypeError, "initial_guess: .*GaitResult.load"),
    (dict(ipopt_options={"max_iter": -5}), ValueError, "ipopt_options: max_iter"),
])
def test_bad_input(kw, exc, word):
    args = dict(terrain=Flat(), nodes=TINY)
    args.update(kw)
    with pytest.raises(exc, match=word):
        solve_gait(**args)


def test_ma57_clear_message():
    try:
        g = solve_gait(Flat(), seed=0, nodes=TINY, ipopt_options=dict(linear_solver="ma57", max_iter=2))
    except ValueError as e:
        assert "ma57" in str(e) and "mumps" in str(e)
    else:  # HSL installed here
        assert g.status_code in (0, -1)


@pytest.mark.slow
def test_stages_chain_and_sum():
    g = solve_gait(Flat(), seed=0, nodes=TINY, ipopt_options=dict(max_iter=3),
                   stages=[{"band_position": 1e-3, "band_velocity": 1e-2}])
    st = g.stats["stages"]
    assert len(st) == 2 and st[0]["settings"] == {"band_position": 1e-3, "band_velocity": 1e-2}
    assert g.iterations == sum(s["iterations"] for s in st) and g.seed == 0
    assert g.settings["band_position"] == 1e-4  # the last stage uses the requested settings
    with pytest.raises(TypeError, match="stages"):
        solve_gait(Flat(), nodes=TINY, stages=["x"])


def test_structured_guess_is_consistent():
    nlp = GaitNLP(Flat(), nodes=SMALL)
    x = nlp.random_guess(3, "structured")
    assert np.all(x >= nlp.lb) and np.all(x <= nlp.ub)
    assert np.array_equal(x, nlp.random_guess(3, "structured"))
    g = nlp.constraints_all(x)
    o0, o1 = nlp.row_offsets["collocation"]
    assert np.abs(g[o0:o1]).max() < 1e-2  # q, v, a are derivatives of one smooth motion
    o0, o1 = nlp.row_offsets["periodic"]
    assert np.abs(g[o0:o0 + 8]).max() < 1e-9  # the end posture is the relabelled start


def _broken(gait, how):
    import copy
    g = copy.deepcopy(gait)
    if how == "penetration":
        g.q[:, 1] -= 0.005                       # the whole gait 5 mm lower
    elif how == "friction cone excess":
        k = int(np.argmax(np.abs(g.contact_forces[..., 1]).max(axis=1)))
        c = int(np.argmax(np.abs(g.contact_forces[k, :, 1])))
        g.contact_forces[k, c, 0] = 2.0 * abs(g.contact_forces[k, c, 1])   # |Ft| = 2 Fn > mu Fn
    elif how == "periodicity (q)":
        g.q[-1, 4] += 0.01
    elif how == "COT recomputed (rel)":
        g.cot *= 1.5
    return g


@pytest.mark.parametrize("check", ["penetration", "friction cone excess", "periodicity (q)", "COT recomputed (rel)"])
def test_verify_catches_each_defect(gait, check):
    """Each check fails on a gait broken in its own way (and the intact gait passes it)."""
    assert verify(gait)[check].passed
    rep = verify(_broken(gait, check))
    assert not rep[check].passed and not rep.ok


@pytest.mark.slow
def test_guess_from_a_gait_at_other_nodes(gait):
    """The (21, 21, 21, 5) fixture gait as the guess of a (31, 31, 31, 7) problem: durations kept,
    q at the domain ends unchanged, q and v at the new nodes on the old Hermite cubics, the
    between-node power slacks the power of the resampled motion; and the refined problem
    converges from it."""
    from amber_opt.nlp.guess import guess_from_gait
    from amber_opt.hermite_simpson import hermite
    finer = (31, 31, 31, 7)
    nlp = GaitNLP(Flat(), nodes=finer)
    x = guess_from_gait(nlp, gait)
    U = nlp.unpack(x)
    starts = np.r_[0, np.cumsum(gait.nodes)]
    for n, D in enumerate(U):
        if D["dt"] > nlp.lb[nlp.layout.dt_idx[n]]:   # (a duration below the new dt bound is clipped up)
            assert D["dt"] * (len(D["q"]) - 1) / 2 == pytest.approx(gait.durations[n], rel=1e-12)
        old = np.arange(starts[n], starts[n + 1])
        assert np.allclose(D["q"][0], gait.q[old[0]]) and np.allclose(D["q"][-1], gait.q[old[-1]])
        # new node 1 (1/30 of the domain; 1/6 in D4) lies 2/3 of the way through the old node pair
        # (0, 1) (1/20 each; 1/4 in D4)
        h = gait.t[old[1]] - gait.t[old[0]]
        q_in = hermite(gait.q[old[0]], gait.v[old[0]], gait.q[old[1]], gait.v[old[1]], h, np.array([2 / 3]))[0]
        qi = nlp.layout.idx(nlp.layout.sl_q)[0]
        assert np.allclose(np.clip(q_in, nlp.lb[qi], nlp.ub[qi]), D["q"][1])
    g0 = nlp.constraints_all(x)
    o0, o1 = nlp.row_offsets["between_node_power"]
    assert np.abs(g0[o0:o1]).max() < 1e-9
    g = solve_gait(Flat(), nodes=finer, initial_guess=gait, ipopt_options=FAST)
    assert g.success and g.iterations < 300, g.summary()
    with pytest.raises(ValueError, match="initial_guess"):
        guess_from_gait(nlp, _shorter(gait))


def _shorter(gait):
    import dataclasses
    return dataclasses.replace(gait, x=gait.x[:-3])


def test_cot_variants(gait, tmp_path):
    """COT in other papers' definitions: positive work only lies in (0, Eq. 11's]; impact losses are
    dissipated energy (>= 0) and add to Eq. 11's; the Eq. 11 value is the gait's COT; the variants
    survive save/load."""
    cv = gait.cot_variants
    assert cv["eq11"] == pytest.approx(gait.cot, rel=1e-12)
    assert 0.0 < cv["positive_work"] <= cv["eq11"]
    assert cv["impact_loss"] >= 0.0
    mgd = cv["energy"] / cv["eq11"]
    assert cv["with_impact_losses"] == pytest.approx(cv["eq11"] + cv["impact_loss"] / mgd, rel=1e-12)
    assert "positive work only" in gait.summary()
    assert GaitResult.load(gait.save(tmp_path / "g.npz")).cot_variants == cv


def _dense_reference(g, dense, band):
    """Worst between-node deficits of ``g`` at fractions k / (dense + 1), from the
    trajectories (hermite + contact_positions), not from the NLP's rows."""
    from amber_opt.hermite_simpson import hermite
    robot, ter, seq = g.robot(), g.terrain, g.contact_sequence()
    s_ = np.arange(1, dense + 1) / (dense + 1)
    starts = np.r_[0, np.cumsum(g.nodes)]
    clear, drift = 0.0, 0.0
    for n in range(len(g.nodes)):
        act = np.array([c in seq.domains[n].active for c in robot.contact_frames])
        idx = np.arange(starts[n], starts[n + 1])
        # a domain's first node is its guard (touchdown) or the previous domain's end
        for j in range(len(idx) - 1):
            k0, k1 = idx[j], idx[j + 1]
            Q = hermite(g.q[k0], g.v[k0], g.q[k1], g.v[k1], g.t[k1] - g.t[k0], s_)
            for qq in Q:
                P = robot.contact_positions(qq)
                phi = ter.distance(P[:, 0], P[:, 1])
                clear = max(clear, float(np.max(np.where(act, 0.0, -band - phi), initial=0.0)))
                drift = max(drift, float(np.max(np.where(act, np.abs(phi) - band, 0.0), initial=0.0)))
    return clear, drift


def test_between_node_check_matches_trajectories(gait):
    """The dense check (the NLP's own rows at 31 fractions) against the same
    figures computed from the trajectories, at the converged gait and at two
    seeded random points of its NLP (where the rows fail by centimetres)."""
    from amber_opt.nlp.refine import between_node_check
    from amber_opt.solve import build_result
    nlp = GaitNLP(Flat(), nodes=SMALL)
    band = nlp.settings.band_position
    xs = [gait.x] + [nlp.random_guess(s) for s in (3, 11)]
    for x in xs:
        g = build_result(nlp, x, success=False, status="test", status_code=0, iterations=0, solve_time=0.0,
                         seed=None)
        chk = between_node_check(nlp, x)
        clear, drift = _dense_reference(g, 31, band)
        assert chk.samples == 5 and chk.dense == 31
        assert chk.clearance == pytest.approx(clear, rel=1e-9, abs=1e-12)
        assert chk.drift == pytest.approx(drift, rel=1e-9, abs=1e-12)
    assert chk.clearance > 1e-3 and chk.where["clearance"]   # the random point does fail
    with pytest.raises(ValueError, match="dense"):
        between_node_check(nlp, gait.x, dense=0)


def test_between_node_check_needs():
    from amber_opt.nlp.refine import BetweenNodeCheck
    ok = BetweenNodeCheck(clearance=5e-6, drift=0.0, samples=5, dense=31)
    assert ok.needs(1e-5) == {}
    low = BetweenNodeCheck(clearance=2e-4, drift=0.0, samples=9, dense=31)
    assert low.needs(1e-5) == {"midpoint_clearance": True, "midpoint_samples": 19}
    both = BetweenNodeCheck(clearance=2e-4, drift=3e-5, samples=5, dense=31)
    assert both.needs(1e-5) == {"midpoint_clearance": True, "midpoint_samples": 11, "band_between_nodes": True}


#: the refinement loop's machinery on a small problem: the paper's NLP at the nodes only (the cost's
#: quadrature on the nodes, Eq. 4 at the nodes), coarse nodes; seed 3 converges there (measured)
LOOP = dict(nodes=(9, 9, 9, 3), power_subintervals=2, dynamics_between_nodes=None)


@pytest.fixture(scope="module")
def small_gait():
    g = solve_gait(Flat(), seed=3, ipopt_options=dict(max_wall_time=120.0), refine=0, **LOOP)
    assert g.success, g.summary()
    return g


@pytest.mark.slow
def test_refine_rounds(small_gait, monkeypatch):
    """solve_gait's refinement loop: a failing check refines the NLP and solves
    again from the gait; rounds are logged, iterations summed, the seed kept;
    the number of rounds is bounded; no check without ``refine``."""
    import amber_opt.nlp.refine as R
    gait, SMALL, FAST = small_gait, LOOP["nodes"], dict(max_wall_time=120.0)
    kw = {k: v for k, v in LOOP.items() if k != "nodes"}
    calls = []
    real = R.between_node_check

    def fake(nlp, x, dense=R.REFINE_SAMPLES):
        chk = real(nlp, x, dense)
        calls.append(nlp.settings.samples_between_nodes(nlp.terrain))
        chk.clearance = 1e-3 if len(calls) == 1 else 0.0   # the first gait fails, the refined one passes
        chk.drift = 0.0   # the loop under test, not the gait (seed 3 refined here fails the drift check: 3 rounds)
        return chk
    monkeypatch.setattr(R, "between_node_check", fake)
    g = solve_gait(Flat(), nodes=SMALL, initial_guess=gait, ipopt_options=FAST, refine=2, **kw)
    log = g.stats["refine"]
    assert calls == [5, 11] and len(log) == 2
    assert log[0]["refined"] == {"midpoint_clearance": True, "midpoint_samples": 11} and log[1]["refined"] == {}
    assert g.settings["midpoint_samples"] == 11 and g.success
    assert g.iterations == log[0]["iterations"] + log[1]["iterations"]
    # a check that always fails stops after `refine` rounds, with the last check logged
    calls.clear()
    monkeypatch.setattr(R, "between_node_check",
                        lambda nlp, x, dense=31: R.BetweenNodeCheck(1e-3, 0.0, nlp.settings.samples_between_nodes(
                            nlp.terrain), dense))
    g = solve_gait(Flat(), nodes=SMALL, initial_guess=gait, ipopt_options=FAST, refine=1, **kw)
    log = g.stats["refine"]
    assert len(log) == 2 and g.settings["midpoint_samples"] == 11 and g.success
    assert log[1]["refined"]["midpoint_samples"] == 23    # wanted, not done: one round only
    # a solve that fails is not checked
    g = solve_gait(Flat(), nodes=SMALL, initial_guess=gait, ipopt_options=dict(FAST, max_iter=5), refine=1, **kw)
    assert g.stats["refine"] == [] and not g.success
    g = solve_gait(Flat(), nodes=SMALL, initial_guess=gait, ipopt_options=dict(FAST, max_iter=5), refine=0, **kw)
    assert "refine" not in g.stats
    with pytest.raises(ValueError, match="refine"):
        solve_gait(Flat(), nodes=SMALL, refine=-1)
    with pytest.raises(ValueError, match="refine_tol"):
        solve_gait(Flat(), nodes=SMALL, refine_tol=0.0)


@pytest.mark.slow
def test_restarts_continue_a_solve_at_the_cap_from_its_last_point(small_gait):
    """``restarts_at_cap``: a solve that stops at the iteration cap is solved again from its last point
    alone (the same as a second solve from that point by hand), at most ``restarts_at_cap`` times;
    every solve is logged and iterations are summed; a solve that converges is not restarted."""
    from amber_opt.experiments.records import make_record
    from amber_opt.solve import AT_THE_CAP
    kw = {k: v for k, v in LOOP.items() if k != "nodes"}
    SMALL, CAP = LOOP["nodes"], dict(max_iter=4, max_wall_time=120.0)
    first = solve_gait(Flat(), nodes=SMALL, seed=1, ipopt_options=CAP, refine=0, **kw)
    by_hand = solve_gait(Flat(), nodes=SMALL, initial_guess=first.x, ipopt_options=CAP, refine=0, **kw)
    g = solve_gait(Flat(), nodes=SMALL, seed=1, ipopt_options=CAP, refine=0, restarts_at_cap=1, **kw)
    assert first.status == by_hand.status == g.status == AT_THE_CAP
    np.testing.assert_array_equal(g.x, by_hand.x)
    assert [r["status"] for r in g.stats["restarts"]] == [AT_THE_CAP] * 2
    assert g.iterations == 8 and g.seed == first.seed == 1 and make_record(0, 1, g)["restarted"] == g.restarts == 1
    assert "8 iterations, max violation" in g.summary() and "(1 restart at the iteration cap)" in g.summary()
    g = solve_gait(Flat(), nodes=SMALL, seed=1, ipopt_options=CAP, refine=0, restarts_at_cap=3, **kw)
    assert len(g.stats["restarts"]) == 4 and g.iterations == 16 and "(3 restarts at" in g.summary()
    # a solve that converges: logged once, not restarted; without restarts, no log
    g = solve_gait(Flat(), nodes=SMALL, initial_guess=small_gait, ipopt_options=dict(max_wall_time=120.0),
                   refine=0, restarts_at_cap=2, **kw)
    assert g.success and len(g.stats["restarts"]) == 1 and make_record(0, 1, g)["restarted"] == 0
    assert "restart" not in g.summary()
    assert "restarts" not in first.stats and make_record(0, 1, first)["restarted"] is first.restarts is None
    with pytest.raises(ValueError, match="restarts_at_cap"):
        solve_gait(Flat(), nodes=SMALL, restarts_at_cap=-1)


def test_gait_files_name_the_path_when_they_cannot_be_read_or_written(tmp_path, gait):
    with pytest.raises(FileNotFoundError, match="directory .*/nonexistent.* does not exist"):
        gait.save(tmp_path / "nonexistent" / "x.npz")
    assert not list(tmp_path.rglob("*.tmp.npz"))
    path = gait.save(tmp_path / "g.npz")
    cut = tmp_path / "cut.npz"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 3])
    with pytest.raises(ValueError, match="cut.npz.* is not a gait file written by amber_opt"):
        GaitResult.load(cut)
