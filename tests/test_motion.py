"""The motion between the nodes (amber_opt.motion) and verify()'s checks on it: the quadratures
against closed forms, the physics against the node figures, and each check failing on a gait
broken on purpose."""
import copy

import numpy as np
import pytest

from amber_opt import verify
from amber_opt.hermite_simpson import (between_node_power, between_points, composite_simpson, hermite,
                                       power_integrals, quadratic_weights, simpson_factors)
from amber_opt.motion import analyse_motion, intervals


def test_composite_simpson_integrates_cubics_and_converges_on_quintics():
    f, w = composite_simpson(4)
    assert np.allclose(f, [0, 0.25, 0.5, 0.75, 1]) and w.sum() == pytest.approx(1.0)
    rng = np.random.default_rng(0)
    c = rng.normal(size=4)
    assert w @ np.polyval(c, f) == pytest.approx(np.polyval(np.polyint(c), 1.0), rel=1e-12)
    c5 = rng.normal(size=6)
    f64, w64 = composite_simpson(64)
    assert w64 @ np.polyval(c5, f64) == pytest.approx(np.polyval(np.polyint(c5), 1.0), rel=1e-6)
    for bad in (0, 3, 2.0, True):
        with pytest.raises(ValueError, match="power_subintervals"):
            composite_simpson(bad)


def test_node_factors_reduce_to_eq10_and_sum_to_the_duration():
    nodes = (5, 3, 7)
    assert np.allclose(simpson_factors(nodes, 2)[:5], [1 / 6, 2 / 3, 1 / 3, 2 / 3, 1 / 6])
    for sub in (2, 4, 8):
        _, wb = between_points(sub)
        c = simpson_factors(nodes, sub)
        per_interval = (np.sum(c) + wb.sum() * sum((M - 1) // 2 for M in nodes)) / sum((M - 1) // 2 for M in nodes)
        assert per_interval == pytest.approx(1.0)


def test_power_quadrature_is_the_integral_of_the_interpolant():
    """One interval: u quadratic through its 3 nodes, v the cubic through (v, a) at its knots;
    the cost's rule with many sub-intervals approaches the exact integral of u v, and the
    between-node power is the product of the two interpolants."""
    rng = np.random.default_rng(1)
    h = 0.3
    u = rng.normal(size=(3, 2)) * 10
    v = rng.normal(size=(3, 2))
    a = rng.normal(size=(3, 2)) * 5
    v[1] = hermite(v[0], a[0], v[2], a[2], h, np.array([0.5]))[0]   # the collocation's midpoint
    s = np.array([0.25, 0.75])
    P = between_node_power(u, v, a, [h], (3,), 4)[0]
    wq = quadratic_weights(s)
    U = wq[0][:, None] * u[0] + wq[1][:, None] * u[1] + wq[2][:, None] * u[2]
    assert np.allclose(P, U * hermite(v[0], a[0], v[2], a[2], h, s))
    # exact integral of the signed power: polynomial product on a fine grid
    t = np.linspace(0, 1, 20001)
    wq = quadratic_weights(t)
    Ut = wq[0][:, None] * u[0] + wq[1][:, None] * u[1] + wq[2][:, None] * u[2]
    Pt = (Ut * hermite(v[0], a[0], v[2], a[2], h, t)).sum(axis=1)
    exact = h * np.trapezoid(Pt, t) if hasattr(np, "trapezoid") else h * np.trapz(Pt, t)
    signed = power_integrals(u, v, [h], (3,), a_act=a, sub=32)
    assert signed["positive"] - signed["negative"] == pytest.approx(exact, rel=1e-6)


def test_motion_of_a_converged_gait(gait):
    """The physics on the motion: a converged gait of the default NLP obeys its dynamics between
    the nodes to the checks' limits, its energy balances, the figures agree with the node ones."""
    m = analyse_motion(gait)
    assert m.cot == pytest.approx(gait.cot, rel=0.05)
    assert m.impact_loss >= 0 and m.negative_work >= 0 and m.positive_work > 0
    assert abs(m.balance_total) <= 0.01 * m.energy_scale
    # the work-energy theorem over the step: W_act + W_contact = losses + m g dz
    W = m.positive_work - m.negative_work + m.contact_work
    assert W == pytest.approx(m.impact_loss + m.weight * m.dz - m.balance_total, abs=1e-9)
    assert len(intervals(gait.nodes)) == sum((M - 1) // 2 for M in gait.nodes)
    assert gait.cot_variants["motion"] == pytest.approx(m.cot, rel=1e-12)
    assert "of the motion" in gait.summary()


def _swing_between_nodes(gait, joint=5, c=8.0):
    """The gait with the knot accelerations of one joint (the stance ankle, loaded) changed so that
    its velocity swings between nodes (v(t) = the gait's v(t) + c s (s - 1/2)(s - 1) on every
    other interval): the node velocities and torques are what they were, the motion between
    them is not. The midpoint accelerations follow the v cubic's slope there."""
    g = copy.deepcopy(gait)
    for j, (_, k0, km, k1) in enumerate(intervals(g.nodes)):
        h = g.t[k1] - g.t[k0]
        if h < 1e-3 or j % 2:
            continue
        # d/ds of c s (s - 1/2)(s - 1): c (3 s^2 - 3 s + 1/2); at s = 0, 1: c/2, at 1/2: -c/4
        g.a[k0, joint] += c / 2 / h
        g.a[k1, joint] += c / 2 / h
        g.a[km, joint] -= c / 4 / h
    return g


def test_verify_catches_work_hidden_between_nodes(gait):
    """A gait whose joint moves between its nodes in a way its nodes do not show: its node
    figures (the reported COT) are unchanged; the motion's COT and the between-node dynamics fail.
    (The swing is odd about each midpoint, so its net work is nil: the energy balance is tested
    below; the forward simulation starts from the knots' q and v with the same torques, which the
    swing leaves as they were.)"""
    rep = verify(gait)
    for name in ("COT of the motion (rel)", "between-node dynamics", "energy balance (rel)", "energy bound (rel)",
                 "forward simulation"):
        assert rep[name].passed, str(rep)
    bad = _swing_between_nodes(gait)
    rep = verify(bad)
    assert not rep["COT of the motion (rel)"].passed, str(rep)
    assert not rep["between-node dynamics"].passed
    # Eq. 10 on the nodes never sees it; the cost's quadrature, with points between the nodes, does
    act = gait.robot().actuated
    nodal = [power_integrals(g.u, g.v[:, act], g.dt, g.nodes)["abs"] for g in (gait, bad)]
    assert nodal[1] == pytest.approx(nodal[0], rel=1e-12)
    assert not rep["COT recomputed (rel)"].passed
    assert not rep.ok


def test_verify_catches_knots_the_dynamics_do_not_reach(gait):
    """A knot moved by 0.05 rad on the swing knee: the interval simulated from the knot before it
    (the same torques) does not arrive there."""
    from amber_opt.motion import intervals
    bad = copy.deepcopy(gait)
    _, k0, km, k1 = intervals(bad.nodes)[3]
    bad.q[k1, 7] += 0.05
    rep = verify(bad)
    assert verify(gait)["forward simulation"].passed and not rep["forward simulation"].passed


def test_verify_catches_work_that_goes_nowhere(gait):
    """10 N m more on every joint, always along its motion: the actuators do work the motion's
    energy does not show (the energy balance), and the node dynamics do not hold."""
    bad = copy.deepcopy(gait)
    act = gait.robot().actuated
    bad.u += 10.0 * np.sign(bad.v[:, act])
    rep = verify(bad)
    assert not rep["energy balance (rel)"].passed and not rep["dynamics residual"].passed


def test_verify_catches_a_climb_on_too_little_work(gait):
    """The same motion claimed to end 0.1 m higher: gravity needs m g dz of positive work, more
    than the gait's actuators do (the energy bound), and the energy no longer balances."""
    bad = copy.deepcopy(gait)
    bad.q[-1, 1] += 0.1
    m = analyse_motion(bad)
    assert m.weight * 0.1 > m.positive_work      # the premise: a flat gait's work cannot lift it 0.1 m
    rep = verify(bad)
    assert not rep["energy bound (rel)"].passed and not rep["energy balance (rel)"].passed


def test_verify_refuses_what_is_not_a_gait(gait_file):
    with pytest.raises(TypeError, match="gait"):
        verify(str(gait_file))


def test_verify_catches_torques_and_forces_out_of_bounds_between_nodes(gait):
    """Torques at the limit at two nodes of an interval and zero at the first: their quadratic
    overshoots the limit between them. A loaded point's normal force falling to zero within an
    interval: its quadratic pulls between the nodes."""
    from amber_opt.motion import intervals
    _, k0, km, k1 = intervals(gait.nodes)[1]
    bad = copy.deepcopy(gait)
    lim = float(np.max(gait.robot().torque_limit))
    bad.u[k0, 0], bad.u[km, 0], bad.u[k1, 0] = 0.0, lim, lim      # peaks at 1.125 lim at s = 3/4
    rep = verify(bad)
    assert verify(gait)["torque limit between nodes"].passed
    assert not rep["torque limit between nodes"].passed
    bad = copy.deepcopy(gait)
    c = 1                                                            # l_toe: active in D1
    nvec = bad.terrain.frame()[1]
    for k, fn in ((k0, 300.0), (km, 30.0), (k1, 0.0)):               # dips to about -17 N near s = 0.8
        bad.contact_forces[k, c] = fn * nvec
    rep = verify(bad)
    assert verify(gait)["friction cone between nodes"].passed
    assert not rep["friction cone between nodes"].passed
