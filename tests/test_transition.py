"""A course: its terrain (straight pieces, smoothed for the NLP), the step between two gaits
(the NLP with boundary states in place of Eq. 8, its Jacobian against central differences, its
verify check broken on purpose), the course's layout and reference, and a short course walked."""
import dataclasses
import math

import numpy as np
import pytest

from amber_opt import Flat, GaitNLP, Ramp, Stairs, verify
from amber_opt.sim.reference import Reference
from amber_opt.terrain import SMOOTH_OFFSET, Course, terrain_from_repr
from amber_opt.transition import (blend_guess, step_advance, transition_boundary, transition_settings,
                                  transition_terrain)
from test_nlp import SMALL, check_jacobian

#: flat, a 0.1 m riser up, a ramp up, its top, a 0.1 m riser down
PIECES = ((-1.0, 0.0, 0.0, 0.0), (0.0, 0.1, 0.5, 0.1), (0.5, 0.1, 1.0, 0.15), (1.0, 0.15, 1.5, 0.15),
          (1.5, 0.05, 2.0, 0.05))


def test_course_terrain_pieces_smooth_profile_and_repr():
    lit = Course(PIECES)
    x = np.array([-3.0, -0.5, 0.25, 0.75, 1.25, 1.75, 4.0])
    assert np.allclose(lit.height(x), [0.0, 0.0, 0.1, 0.125, 0.15, 0.05, 0.05])   # the ends continue
    assert np.allclose(lit.distance_grad(x, 0 * x)[0], [0, 0, 0, -0.1, 0, 0, 0])
    assert np.allclose(lit.normal(np.array([0.75]))[0], np.array([-0.1, 1.0]) / math.hypot(0.1, 1.0))
    assert lit.riser_height == pytest.approx(0.1)
    assert terrain_from_repr(repr(lit)) == lit
    s = 0.002
    smooth = Course(PIECES, sharpness=s)
    assert terrain_from_repr(repr(smooth)) == smooth and smooth.literal() == lit
    # the smooth profile's slope is its height's derivative, at seeded random points
    xs = np.random.default_rng(0).uniform(-1.5, 2.5, 400)
    h = 1e-6
    fd = (smooth.height(xs + h) - smooth.height(xs - h)) / (2 * h)
    assert np.abs(fd + smooth.distance_grad(xs, 0 * xs)[0]).max() < 1e-6
    # away from the junctions it is the pieces; at a riser it contains the real corner
    far = np.abs(xs[:, None] - np.array([0.0, 0.5, 1.0, 1.5])[None, :]).min(axis=1) > 30 * s
    assert np.abs(smooth.height(xs[far]) - lit.height(xs[far])).max() < 1e-9
    xr = np.linspace(-0.05, 0.05, 2001)
    assert (smooth.height(xr) - lit.height(xr)).min() > -math.exp(-SMOOTH_OFFSET) * 0.1 - 1e-12
    xc = np.linspace(0.95, 1.05, 2001)                              # a convex corner: s ln 2 |slope change| below
    assert (smooth.height(xc) - lit.height(xc)).min() > -s * math.log(2) * 0.1 - 1e-12
    for bad, field in ((dict(pieces=()), "pieces"), (dict(pieces=((0, 0, 1, 0), (1.5, 0, 2, 0))), "pieces"),
                       (dict(pieces=((0, 0, -1, 0),)), "pieces"), (dict(pieces=PIECES, sharpness=-1.0), "sharpness"),
                       (dict(pieces="flat"), "pieces")):
        with pytest.raises(ValueError, match=f"^{field}:"):
            Course(**bad)


def test_terrain_segments():
    assert Flat().segments(0.0, 1.0) == [(0.0, 0.0, 1.0, 0.0)]
    (xa, za, xb, zb), = Ramp(0.1).segments(0.0, 1.0)
    assert (xa, za, xb) == (0.0, 0.0, 1.0) and zb == pytest.approx(math.tan(0.1))
    treads = Stairs(-0.1).segments(0.0, 1.0)          # edges at 0.15 and 0.65: three treads
    assert [round(t[0], 9) for t in treads] == [0.0, 0.15, 0.65] and [t[1] for t in treads] == [0.0, -0.1, -0.2]
    assert all(t[1] == t[3] for t in treads)


def _ramped(gait, alpha):
    """A stand-in gait 'of a ramp': the gait's arrays, a ramp's terrain (for layouts only)."""
    return dataclasses.replace(gait, terrain=Ramp(alpha))


def test_boundary_nlp_jacobian_fd_rows_and_bounds(gait):
    """The NLP of a step between two gaits on a smoothed course: its Jacobian against central
    differences, Eq. 8's rows gone but the COM travel's, the two states held by bounds."""
    ter = Course(((-2.0, 0.0, 0.0, 0.0), (0.0, 0.0, 2.0, 0.2)), sharpness=0.002)
    nq, nv = gait.q.shape[1], gait.v.shape[1]
    bnd = dict(start=list(np.r_[gait.q[0], gait.v[0]]), end=list(np.r_[gait.q[-1], gait.v[-1]]))
    nlp = GaitNLP(ter, nodes=SMALL, boundary=bnd, d_min=0.05)
    for seed in (0, 1):
        check_jacobian(nlp, nlp.random_guess(seed, "uniform"))
    o0, o1 = nlp.row_offsets["periodic"]
    assert o1 - o0 == 1                                             # the COM travel row only
    assert GaitNLP(Flat(), nodes=SMALL).row_offsets["periodic"][1] - GaitNLP(Flat(), nodes=SMALL).row_offsets[
        "periodic"][0] > 1
    L = nlp.layout
    first, last = L.node_off[L.domain_nodes[0][0]], L.node_off[L.domain_nodes[-1][-1]]
    q0 = first + L.sl_q.start + np.arange(nq)
    assert nlp.lb[q0[0]] < -0.5 and nlp.ub[q0[0]] > 2.0                # x at the start: the anchor's
    for cols, tgt in ((q0[1:], gait.q[0, 1:]), (first + L.sl_v.start + np.arange(nv), gait.v[0]),
                      (last + L.sl_q.start + np.arange(nq), gait.q[-1]), (last + L.sl_v.start + np.arange(nv), gait.v[-1])):
        mid = 0.5 * (nlp.lb[cols] + nlp.ub[cols])
        assert np.all(nlp.ub[cols] - nlp.lb[cols] <= 2e-3 + 1e-12) and np.allclose(mid, tgt, atol=1e-3)
    for bad in ({"start": [0.0] * 3}, {"start": [0.0] * (nq + nv)}, "x", {"start": ["a"], "end": [1.0]}):
        with pytest.raises(ValueError, match="^boundary:"):
            GaitNLP(ter, nodes=SMALL, boundary=bad)
    with pytest.raises(ValueError, match="^boundary_band:"):
        GaitNLP(ter, nodes=SMALL, boundary=bnd, boundary_band=0.0)


def test_transition_pieces_settings_and_guess(gait):
    ramp = _ramped(gait, 0.1)
    ter = transition_terrain(gait, ramp)
    dx, _ = step_advance(ramp)
    assert ter.literal().height(np.array([-0.5, 0.0]))[0] == 0.0
    assert ter.literal().height(np.array([dx]))[0] == pytest.approx(dx * math.tan(0.1))
    st = transition_settings(gait, ramp)
    assert st["boundary"] == transition_boundary(gait, ramp) and st["speed"] is None and st["d_min"] < 0.1
    nlp = GaitNLP(ter, nodes=gait.nodes, **st)
    x = blend_guess(nlp, gait, gait)                                # a gait blended with itself is itself
    assert np.allclose(nlp.layout.node_view(x), nlp.layout.node_view(np.clip(gait.x, nlp.lb, nlp.ub)))


def test_solved_transition_verifies_and_a_broken_end_fails(gait):
    """A step from the gait to itself on its own ground (a course of one flat piece) converges
    and verifies, no dearer than the gait (which is feasible for it, and its first guess: the ends
    are the same, the interior may find a cheaper motion); moving its last state off the boundary
    fails 'boundary states'."""
    from amber_opt.transition import solve_transition
    g = solve_transition(gait, gait)
    assert g.success, g.status
    rep = verify(g)
    assert rep.ok, str(rep)
    assert "periodicity (q)" not in [c.name for c in rep.checks]
    assert rep["boundary states"].value <= g.settings["boundary_band"] + 1e-6
    assert g.cot_motion < 1.02 * gait.cot_motion
    bad = dataclasses.replace(g, q=g.q.copy())
    bad.q[-1, 4] += 0.01
    assert not verify(bad)["boundary states"].passed


def test_course_layout_and_reference(gait):
    from amber_opt.sim.course import CourseReference, plan_course
    q = gait.q.copy()
    q[:, 1] -= 0.1 * gait.t / gait.t[-1]                             # a stand-in stepping down 0.1 m a step
    stairs = dataclasses.replace(gait, terrain=Stairs(-0.1), q=q)
    plan = plan_course([("flat", gait, 2), ("down", stairs, 2), (gait, 1)], transition="switch")
    dx, _ = step_advance(gait)
    assert plan.steps == 5 and [s[:3] for s in plan.sections] == [("flat", 0, 2), ("down", 2, 2), ("Flat()", 4, 1)]
    assert [t["kind"] for t in plan.transitions] == ["switch", "switch"]
    assert np.allclose(np.diff(plan.toes[:, 0]), dx)
    # every stance toe stands on the course; the staircase's risers are 0.15 m ahead of its toes
    ter = plan.terrain
    assert np.allclose(ter.height(plan.toes[:, 0]), plan.toes[:, 1])
    for s in (2, 3):
        x = plan.toes[s, 0]
        assert ter.height(np.array([x + 0.149]))[0] == pytest.approx(plan.toes[s, 1])
        assert ter.height(np.array([x + 0.151]))[0] == pytest.approx(plan.toes[s, 1] - 0.1)
    assert plan.toes[-1, 1] == pytest.approx(-0.2)
    # a course of one gait is that gait's reference
    one = plan_course([(gait, 4)])
    ref, base = CourseReference(one, gait.robot()), Reference(gait, gait.robot())
    for step in (0, 1, 3, 5):                                        # 5: past the course, the gait repeats
        assert ref.hip_start(step) == pytest.approx(base.hip_start(step))
        assert ref.step_at(base.hip_start(step) + 0.01) == base.step_at(base.hip_start(step) + 0.01) == step
        for tau in (0.0, 0.3 * base.T, base.T):
            for a, b in zip(ref.at(step, tau)[:4], base.at(step, tau)[:4]):
                assert np.allclose(a, b)
        assert ref.active(step, 0) == base.active(step, 0)
    for bad, match in ((dict(sections=[]), "sections"), (dict(sections=[(gait, 0)]), "sections"),
                       (dict(sections=[(gait, 1), (gait, 1)], transition="jump"), "transition"),
                       (dict(sections=[(gait, 1), (gait, 1)], transition=["switch"] * 2), "transition")):
        with pytest.raises(ValueError, match=f"^{match}"):
            plan_course(**bad)
    with pytest.raises(TypeError, match=r"^sections\[0\]: expected a GaitResult"):
        plan_course([("flat", "gait.npz", 2)])
    with pytest.raises(TypeError, match=r"^sections\[0\]: expected a GaitResult"):
        plan_course([(None, 2)])


def test_a_course_of_one_gait_walks(gait):
    pytest.importorskip("mujoco")
    from amber_opt.sim import simulate
    from amber_opt.sim.course import simulate_course
    res = simulate_course([("flat", gait, 4)], extra_steps=1)
    assert res.completed, res.summary()
    alone = simulate(gait, steps=5, check=False)
    sec, = res.sections
    assert sec.reached == 4 and abs(sec.sim_cot - alone.cot) < 0.15 * alone.cot
    assert sec.plan_cot == pytest.approx(gait.cot_motion)
