"""The compiled contact schedule (amber_opt.nlp.schedule), on its own: no robot, no NLP."""
import numpy as np
import pytest

from amber_opt.hybrid import ACTIVE, GUARD, INACTIVE, heel_toe_walking
from amber_opt.nlp.schedule import compile_schedule, impulse_points

FRAMES = ("l_heel", "l_toe", "r_heel", "r_toe")
BODY = (6, 6, 9, 9)              # heel and toe of a leg on one body (the foot)
PERM = np.array([2, 3, 0, 1])    # relabelling swaps the legs
NODES = (5, 5, 5, 3)


def domain_nodes(nodes=NODES):
    s = np.cumsum((0,) + nodes)
    return [np.arange(s[i], s[i + 1]) for i in range(len(nodes))]


def sched(transcription, nodes=NODES):
    seq = heel_toe_walking().with_nodes(nodes)
    return compile_schedule(seq, FRAMES, BODY, PERM, domain_nodes(nodes), transcription)


def test_modes_follow_the_sequence():
    S = sched("index1")
    D = domain_nodes()
    want = {0: ("l_heel", "l_toe"), 1: ("l_toe",), 2: ("r_heel", "l_toe"), 3: ("r_heel", "r_toe", "l_toe")}
    for n, nodes in enumerate(D):
        for g in nodes:
            for c, name in enumerate(FRAMES):
                if name in want[n]:
                    assert S.modes[g, c] == ACTIVE
                elif g == nodes[-1] and ((n == 1 and name == "r_heel") or (n == 2 and name == "r_toe")):
                    assert S.modes[g, c] == GUARD       # struck at the next transition
                else:
                    assert S.modes[g, c] == INACTIVE
    # guards impose their position row, nothing else
    g2 = D[1][-1]
    assert S.imposed[g2, 2].tolist() == [True, False, False]


def test_index1_imposes_velocity_only_after_a_strike():
    S = sched("index1")
    D = domain_nodes()
    act = S.modes == ACTIVE
    assert not S.imposed[..., 0][act].any()                        # never position at active nodes
    first_after_strike = {D[2][0], D[3][0]}                        # D3 and D4 follow strikes
    for g in range(len(S.modes)):
        for c in range(4):
            if act[g, c] and S.imposed[g, c, 2]:
                assert g in first_after_strike
    # D3's first node: the struck heel and the stance toe are held in both directions
    assert S.imposed[D[2][0], 2].tolist() == [False, True, True]
    assert S.imposed[D[2][0], 1].tolist() == [False, True, True]


def test_flat_foot_second_point_frees_its_tangential_row():
    S = sched("index1")
    D = domain_nodes()
    g = D[3][0]                                                    # D4 after the toe strike: right foot flat
    assert S.imposed[g, 2, 1] and not S.imposed[g, 3, 1]           # heel keeps t, toe gives it up
    assert S.imposed[g, 3, 2]                                      # the normal row stays
    assert (3, 3) in S.free_t_first and len(S.free_t_first) == 1
    assert S.flat_second[g, 3] and not S.flat_second[g, 2]
    assert S.flat_second[D[0][0], 1] and not S.flat_second[D[1][0]].any()


def test_endpoint_frees_midpoints_and_continuing_contacts():
    S = sched("endpoint")
    D = domain_nodes()
    for n, nodes in enumerate(D):
        for k, g in enumerate(nodes):
            for c in range(4):
                if S.modes[g, c] == ACTIVE and k % 2 == 1:
                    assert not S.imposed[g, c, 0] and not S.imposed[g, c, 2] and (S.imposed[g, c, 1] or c in (1, 3))
    # D2's first node: the toe was active before, no impact: position and velocity free
    assert S.imposed[D[1][0], 1].tolist() == [False, False, False]
    # D3's first node: the struck heel was at a guard (position held), impact: velocity imposed
    assert S.imposed[D[2][0], 2].tolist() == [False, True, True]


def test_literal_imposes_everything_active():
    S = sched("literal")
    act = S.modes == ACTIVE
    assert S.imposed[act].all()
    assert not S.free_t_first and not S.imposed[S.modes == INACTIVE].any()


@pytest.mark.parametrize("tr", ["index1", "endpoint", "literal"])
def test_a_pure_function(tr):
    a, b = sched(tr), sched(tr)
    assert np.array_equal(a.modes, b.modes) and np.array_equal(a.imposed, b.imposed)
    assert a.free_t_first == b.free_t_first and a.impulse_points == b.impulse_points
    assert sched(tr, (7, 5, 9, 3)).modes.shape == (24, 4)


def test_impulse_points_are_the_points_in_contact_after_each_strike():
    seq = heel_toe_walking()
    # right heel strike: heel and the stance toe; right toe strike: the whole right foot and the left toe
    assert impulse_points(seq, list(FRAMES), PERM) == ((), (1, 2), (1, 2, 3), ())


# ---------------------------------------------------------------- blocks alone
from amber_opt.nlp.blocks import Collocation, FrictionCone, PowerSplit  # noqa: E402
from amber_opt.nlp.layout import Layout  # noqa: E402
from types import SimpleNamespace  # noqa: E402


def _layout():
    return Layout(nq=2, nv=2, nu=1, nc=1, nodes=(5, 3), impulse_points=((), ()), power_slacks=2)


def test_collocation_is_exact_on_a_cubic():
    """Hermite-Simpson (Eq. 3) is exact for a cubic q with v = q', a = q'': every row is 0;
    a perturbed midpoint velocity shows up in the rows of its interval only."""
    L = _layout()
    x = np.zeros(L.n)
    c = np.array([[0.3, -1.0, 0.5, 2.0], [1.0, 0.2, -0.7, 0.4]])        # q_i(t) = sum c_ij t^j
    t0 = 0.0
    for n, nodes in enumerate(L.domain_nodes):
        dt = 0.1 * (n + 1)
        x[L.dt_idx[n]] = dt
        for k, g in enumerate(nodes):
            t = t0 + k * dt / 2
            o = L.node_off[g]
            x[o + L.sl_q.start:o + L.sl_q.stop] = c @ t ** np.arange(4)
            x[o + L.sl_v.start:o + L.sl_v.stop] = c[:, 1:] @ (np.arange(1, 4) * t ** np.arange(3))
            x[o + L.sl_a.start:o + L.sl_a.stop] = c[:, 2:] @ (np.array([2, 6]) * t ** np.arange(2))
        t0 += (len(nodes) - 1) * dt / 2
    blk = Collocation(L)
    E = SimpleNamespace(x=x, X=L.node_view(x))
    assert blk.values(E).shape == (blk.rows,) and np.abs(blk.values(E)).max() < 1e-12
    o = L.node_off[L.domain_nodes[0][1]]
    x[o + L.sl_v.start] += 1e-3
    r = blk.values(SimpleNamespace(x=x, X=L.node_view(x))).reshape(-1, 4, L.nv)
    assert np.abs(r[0]).max() > 1e-5 and np.abs(r[1:]).max() < 1e-12


def test_friction_cone_and_power_split_values():
    L = _layout()
    x = np.random.default_rng(0).normal(size=L.n)
    X = L.node_view(x)
    lam = X[:, L.sl_lam].reshape(L.N, 1, 3)
    cone = FrictionCone(L, 0.6)
    assert np.allclose(cone.values(SimpleNamespace(lam=lam)), (0.6 * lam[..., 0] - lam[..., 1] - lam[..., 2]).ravel())
    pw = PowerSplit(L, [1])
    E = SimpleNamespace(s=X[:, L.sl_s], u=X[:, L.sl_u], v=X[:, L.sl_v])
    assert np.allclose(pw.values(E), (E.s[:, 0] - E.s[:, 1] - E.u[:, 0] * E.v[:, 1]))
    # bounds come from the schedule: the cone is >= 0 where active, free elsewhere
    S = SimpleNamespace(active=np.array([[True], [False], [True], [False], [False], [True], [True], [False]]))
    lo, hi = cone.bounds(S, None)
    assert np.array_equal(lo == 0, S.active.ravel()) and np.isinf(hi).all()
