"""The batched evaluation path: against the per-node Pinocchio reference and against FD."""
import numpy as np
import pytest

from amber_opt import Flat, GaitNLP, NodeTerms, load_amber3
from amber_opt.batch import BatchTerms
from fd import assert_close, jac_fd

SEEDS = [0, 1, 2, 3]


@pytest.fixture(scope="module")
def robot():
    return load_amber3()


@pytest.fixture(scope="module")
def bt(robot):
    return BatchTerms(robot)


def states(robot, seed, B=5):
    rng = np.random.default_rng(seed)
    Q = rng.uniform(-1, 1, (B, robot.nq))
    V = rng.normal(size=(B, robot.nv))
    A = rng.normal(size=(B, robot.nv)) * 5
    F = rng.normal(size=(B, robot.nc, 2)) * 100
    return Q, V, A, F


def batched(bt, Q, V, A, F):
    pos, J, P = bt.points(Q, bt.pinocchio_kinematics(Q))
    H = bt.hessians(P)
    vel, dvel = bt.velocities(J, H, V)
    acc, daq, dav = bt.accelerations(J, H, P, V, A)
    return dict(pos=pos, J=J, vel=vel, dvel=dvel, acc=acc, dacc_q=daq, dacc_v=dav, jtf_dq=bt.jtf_dq(H, F))


@pytest.mark.parametrize("seed", SEEDS)
def test_batch_matches_per_node_reference(robot, bt, seed):
    """Every batched term equals Pinocchio's per-node frame and point derivatives."""
    Q, V, A, F = states(robot, seed)
    out = batched(bt, Q, V, A, F)
    T, T0 = NodeTerms(robot, with_acceleration=True), NodeTerms(robot, with_acceleration=True)
    u = np.zeros(robot.nu)
    for b in range(len(Q)):
        T.calc(Q[b], V[b], A[b], u, F[b])
        T0.calc(Q[b], V[b], A[b], u, np.zeros_like(F[b]))
        ref = dict(pos=T.pos, J=T.J, vel=T.vel, dvel=T.dvel_dq, acc=T.acc, dacc_q=T.dacc_dq, dacc_v=T.dacc_dv,
                   jtf_dq=T0.d_q - T.d_q)
        for k, r in ref.items():
            assert_close(out[k][b], r, rtol=1e-12, atol=1e-11, what=k)


@pytest.mark.parametrize("seed", SEEDS)
def test_batch_derivatives_fd(robot, bt, seed):
    """Central differences of the batched values give the batched derivatives."""
    Q, V, A, F = states(robot, 10 + seed, B=1)
    out = batched(bt, Q, V, A, F)

    def f(key, q=Q[0], v=V[0], a=A[0]):
        return batched(bt, q[None], v[None], a[None], F)[key][0].ravel()

    nc, nv = robot.nc, robot.nv
    Jq = jac_fd(lambda x: f("pos", q=x), Q[0]).reshape(nc, 2, nv)
    assert_close(out["J"][0], Jq, what="dpos/dq")
    assert_close(out["dvel"][0], jac_fd(lambda x: f("vel", q=x), Q[0]).reshape(nc, 2, nv), what="dvel/dq")
    assert_close(out["J"][0], jac_fd(lambda x: f("vel", v=x), V[0]).reshape(nc, 2, nv), what="dvel/dv")
    assert_close(out["dacc_q"][0], jac_fd(lambda x: f("acc", q=x), Q[0]).reshape(nc, 2, nv), what="dacc/dq")
    assert_close(out["dacc_v"][0], jac_fd(lambda x: f("acc", v=x), V[0]).reshape(nc, 2, nv), what="dacc/dv")
    assert_close(out["J"][0], jac_fd(lambda x: f("acc", a=x), A[0]).reshape(nc, 2, nv), what="dacc/da")

    def jtf(q):
        J = batched(bt, q[None], V, A, F)["J"][0]
        return np.einsum("cin,ci->n", J, F[0])
    assert_close(out["jtf_dq"][0], jac_fd(jtf, Q[0]), what="d(J^T f)/dq")


def test_evaluator_matches_node_terms():
    """The NLP's evaluation data (all nodes at once) against NodeTerms node by node."""
    nlp = GaitNLP(Flat(), nodes=(3, 3, 3, 3))
    x = nlp.random_guess(4, "uniform")
    E = nlp.evaluator(x, deriv=True)
    T = NodeTerms(nlp.robot, with_acceleration=True)
    for g in range(nlp.layout.N):
        T.calc(E.q[g], E.v[g], E.a[g], E.u[g], E.F[g])
        for k, r in dict(res=T.res, dq=T.d_q, dv=T.d_v, da=T.d_a, pos=T.pos, J=T.J, vel=T.vel, dvel=T.dvel_dq,
                         acc=T.acc, dacc_q=T.dacc_dq, dacc_v=T.dacc_dv).items():
            assert_close(getattr(E, k)[g], r, rtol=1e-12, atol=1e-10, what=k)
        # d f_world / d (lam_n, lam_x-, lam_x+) = (n, -t, t)
        dF = np.stack([nlp.nvec, -nlp.t, nlp.t], axis=1)
        dl = (T.d_f @ dF).transpose(1, 0, 2)                   # (nv, nc, 3)
        assert_close(E.dlam[g], dl, rtol=1e-12, atol=1e-10, what="dlam")
    # the values-only call gives the same values
    E2 = nlp.evaluator(x + 0.0, deriv=False)
    assert not E2.deriv
    for k in ("res", "pos", "vel", "acc", "mid_pos"):
        assert_close(getattr(E2, k), getattr(nlp.evaluator(x, deriv=True), k), rtol=1e-12, atol=1e-10, what=k)


def test_nonplanar_chain_is_refused(robot):
    """A chain whose axes are not all about y cannot use the batched path: it says so."""
    import pinocchio as pin
    from dataclasses import replace
    m = robot.model.copy()
    j = m.getJointId("l_knee")
    m.jointPlacements[j] = pin.SE3(pin.utils.rotate("x", 0.3), m.jointPlacements[j].translation)
    bad = replace(robot, model=m)
    with pytest.raises(ValueError, match="robot"):
        BatchTerms(bad)
