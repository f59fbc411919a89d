"""Terrains (Eqs. 16-17): distance derivatives, geometry, equivalences, NLP Jacobians on ramps and stairs."""
import pickle

import numpy as np
import pytest

from amber_opt import Flat, GaitNLP, Ramp, Stairs
from amber_opt.terrain import terrain_from_repr
from fd import FD_TOL, step
from amber_opt.terrain import parse_terrain
from test_nlp import SMALL, check_jacobian

TERRAINS = [Flat(), Ramp(0.2), Ramp(-0.1), Stairs(0.1), Stairs(-0.1), Stairs(0.08, w=0.4, w_front=0.1),
            Stairs(0.08, sharpness=0.01), Stairs(-0.1, profile="literal"), Stairs(0)]


def _points(terrain, seed, n=40):
    rng = np.random.default_rng(seed)
    px = rng.uniform(-1.2, 1.6, n)
    pz = rng.uniform(-0.3, 0.3, n)
    if isinstance(terrain, Stairs) and terrain.h != 0:
        e = terrain.edges(-1.2, 1.6)
        if terrain.profile == "literal":
            # its derivative exists away from the edges only
            keep = np.min(np.abs(px[:, None] - e[None, :]), axis=1) > 1e-4
            px, pz = px[keep], pz[keep]
        else:
            # and through the smooth blends, where the slope is steep
            shift = -np.sign(terrain.h) * 7 * terrain.sharpness
            near = (e[:, None] + shift + terrain.sharpness * rng.uniform(-4, 4, (len(e), 5))).ravel()
            px = np.r_[px, near]; pz = np.r_[pz, rng.uniform(-0.3, 0.3, len(near))]
    return px, pz


@pytest.mark.parametrize("terrain", TERRAINS, ids=repr)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_distance_gradient_fd(terrain, seed):
    px, pz = _points(terrain, seed)
    gx, gz = terrain.distance_grad(px, pz)
    hx, hz = step(px), step(pz)
    fx = (terrain.distance(px + hx, pz) - terrain.distance(px - hx, pz)) / (2 * hx)
    fz = (terrain.distance(px, pz + hz) - terrain.distance(px, pz - hz)) / (2 * hz)
    scale = max(1.0, np.abs(gx).max())
    assert np.abs(gx - fx).max() < FD_TOL * scale
    assert np.abs(gz - fz).max() < FD_TOL


@pytest.mark.parametrize("terrain", TERRAINS, ids=repr)
def test_pickle_and_repr_recreate(terrain):
    assert pickle.loads(pickle.dumps(terrain)) == terrain
    assert eval(repr(terrain)) == terrain  # noqa: S307
    assert terrain_from_repr(repr(terrain)) == terrain


def test_frames_and_normals():
    t, n = Ramp(0.2).frame()
    assert np.allclose(t, [np.cos(0.2), np.sin(0.2)]) and np.allclose(n, [-np.sin(0.2), np.cos(0.2)])
    # the normal is the distance gradient's direction on a ramp
    gx, gz = Ramp(0.2).distance_grad(np.array([0.3]), np.array([0.0]))
    g = np.array([gx[0], gz[0]])
    assert np.allclose(g / np.linalg.norm(g), n)
    assert np.allclose(Stairs(0.1).normal(np.zeros(3)), [[0, 1]] * 3)
    assert np.allclose(Stairs(0.1).tangent(np.zeros(2)), [[1, 0]] * 2)


def test_stairs_geometry():
    S = Stairs(0.1)            # w = 0.5, w_front = 0.15, w_back = -0.35
    assert S.front == pytest.approx(0.15) and S.back == pytest.approx(-0.35)
    assert S.step_run == 0.5 and S.step_height == 0.1 and S.step_slope == 0.0 and not S.planar
    L = S.literal()
    # Eq. 17 on the three treads a step touches: -h behind w_back, 0 between, +h ahead of w_front
    assert np.allclose(L.height([-0.4, -0.3, 0.0, 0.14, 0.16, 0.6]), [-0.1, 0, 0, 0, 0.1, 0.1])
    # the stance foot's tread (x in [-0.2, 0]) and the landing tread (x in [0.3, 0.5]) are level
    assert np.allclose(S.height(np.linspace(-0.25, 0.05, 31)), 0.0, atol=1e-6)  # 13 sharpness from the blend
    assert np.allclose(S.height(np.linspace(0.25, 0.55, 31)), 0.1, atol=1e-6)
    # the smooth surface contains the real one (to exp(-7) h) on ascent and descent
    for T in (Stairs(0.1), Stairs(-0.1), Stairs(0.08, sharpness=0.01)):
        x = np.linspace(-1.5, 1.5, 200001)
        gap = T.height(x) - T.literal().height(x)
        assert gap.min() > -np.exp(-7) * abs(T.h) * 1.01
        assert np.abs(np.diff(T.height(x))).max() < 1e-4  # continuous at this resolution
    assert Stairs(0).planar and Stairs(0).step_run is None


def test_pitch_range_rule():
    assert GaitNLP(Flat(), nodes=SMALL).settings.pitch_range == (-0.15, 0.15)
    assert GaitNLP(Ramp(0.1), nodes=SMALL).settings.pitch_range == (-0.15, 0.15)
    # the paper's +-|alpha| on a steep ramp, narrowed by the walking margin pitch_max (the walk preset)
    assert GaitNLP(Ramp(-0.2), nodes=SMALL).settings.pitch_range == (-0.2, 0.2)
    assert GaitNLP(Ramp(-0.2), nodes=SMALL, pitch_max=0.15).settings.pitch_range == (-0.15, 0.15)
    assert GaitNLP(Flat(), nodes=SMALL, pitch_max=0.15).settings.pitch_range == (-0.15, 0.15)
    assert GaitNLP(Ramp(0.2), nodes=SMALL, pitch_max=0.18).settings.pitch_range == (-0.18, 0.18)
    assert GaitNLP(Ramp(0.2), nodes=SMALL, pitch_range=(-0.2, 0.1)).settings.pitch_range == (-0.2, 0.1)
    for bad in (0.0, -0.1, True, float("nan")):
        with pytest.raises(ValueError, match="pitch_max"):
            GaitNLP(Ramp(0.2), nodes=SMALL, pitch_max=bad)


def test_ascents_raise_the_hip_speed_margin():
    """ascent_hip_speed_min (0.5 m/s): on a ramp rising at least ascent_angle (0.05 rad) the hip-speed
    bound of every node is raised to it; descents, gentler ramps, flat ground and stairs keep
    hip_speed_min; ascent_angle moves the threshold (at 0.15, Ramp(0.2) only);
    hip_speed_min=None (the paper's NLP) and ascent_hip_speed_min=None turn it off; a larger
    hip_speed_min wins; bad values are refused by name."""
    from amber_opt.nlp.settings import ASCENT_ANGLE, ASCENT_HIP_SPEED_MIN, HIP_SPEED_MIN

    def vx_lb(nlp):
        return nlp.lb[nlp.layout.idx(nlp.layout.sl_v)[:, 0]]

    assert 0.1 >= ASCENT_ANGLE > 0.0
    for ascent in (Ramp(0.2), Ramp(0.1)):
        nlp = GaitNLP(ascent, nodes=SMALL)
        assert nlp.settings.hip_speed_min == ASCENT_HIP_SPEED_MIN and np.all(vx_lb(nlp) == ASCENT_HIP_SPEED_MIN)
    for other in (Ramp(-0.2), Ramp(-0.1), Ramp(0.04), Flat(), Stairs(0.08, w=0.5)):
        nlp = GaitNLP(other, nodes=SMALL)
        assert nlp.settings.hip_speed_min == HIP_SPEED_MIN and np.all(vx_lb(nlp) == HIP_SPEED_MIN), other
    assert GaitNLP(Ramp(0.1), nodes=SMALL, ascent_angle=0.15).settings.hip_speed_min == HIP_SPEED_MIN
    assert GaitNLP(Ramp(0.2), nodes=SMALL, ascent_angle=0.15).settings.hip_speed_min == ASCENT_HIP_SPEED_MIN
    assert GaitNLP(Ramp(0.04), nodes=SMALL, ascent_angle=0.0).settings.hip_speed_min == ASCENT_HIP_SPEED_MIN
    assert GaitNLP(Ramp(0.2), nodes=SMALL, hip_speed_min=None).settings.hip_speed_min is None
    assert GaitNLP(Ramp(0.2), nodes=SMALL, ascent_hip_speed_min=None).settings.hip_speed_min == HIP_SPEED_MIN
    assert GaitNLP(Ramp(0.2), nodes=SMALL, hip_speed_min=0.7).settings.hip_speed_min == 0.7
    for bad in (0.0, -0.5, True, float("nan"), 5.0):
        with pytest.raises(ValueError, match="ascent_hip_speed_min"):
            GaitNLP(Ramp(0.2), nodes=SMALL, ascent_hip_speed_min=bad)
    for bad in (-0.1, 2.0, True, float("nan"), "0.1"):
        with pytest.raises(ValueError, match="ascent_angle"):
            GaitNLP(Ramp(0.2), nodes=SMALL, ascent_angle=bad)


@pytest.mark.parametrize("other", [Ramp(0.0), Stairs(0.0), Stairs(0.0, w=0.3, profile="literal")], ids=repr)
def test_zero_terrains_are_flat(other):
    a, b = GaitNLP(Flat(), nodes=SMALL), GaitNLP(other, nodes=SMALL)
    for seed in (0, 1):
        x = a.random_guess(seed, "uniform")
        assert np.array_equal(a.constraints(x), b.constraints(x))
        assert np.array_equal(a.jacobian(x), b.jacobian(x))
    assert np.array_equal(a.lb, b.lb) and np.array_equal(a.ub, b.ub)
    assert np.array_equal(a.cl, b.cl) and np.array_equal(a.cu, b.cu)
    assert [blk.name for blk in a.blocks] == [blk.name for blk in b.blocks]


@pytest.mark.parametrize("terrain", [Ramp(0.2), Stairs(0.1, sharpness=0.01), Stairs(-0.1)], ids=repr)
@pytest.mark.parametrize("seed", [3, 4])
def test_nlp_jacobian_fd_on_terrains(terrain, seed):
    nlp = GaitNLP(terrain, nodes=SMALL)
    assert ("sole_clearance" in nlp.row_offsets) == (not terrain.planar)
    r, c = nlp.jacobianstructure_all()
    assert len(set(zip(r.tolist(), c.tolist()))) == len(r), "duplicate (row, col) pairs"
    x = nlp.random_guess(seed, "uniform")
    if not terrain.planar:
        # put the feet where the smooth profile is steep, so its derivative is exercised
        L = nlp.layout
        x[L.node_off + L.sl_q.start] = np.linspace(-0.5, 0.9, L.N) + 0.1 * np.sin(np.arange(L.N))
    check_jacobian(nlp, x)


def test_stairs_periodic_map_and_travel():
    nlp = GaitNLP(Stairs(0.08), nodes=SMALL)           # d_min = 1.0 > w: travel bound follows the run
    assert nlp.d_lower == pytest.approx(0.45)
    o0, o1 = nlp.row_offsets["periodic"]
    cl, cu = nlp.bounds_all()
    blk = next(b for b in nlp.blocks if b.name == "periodic")
    z_row = o0 + blk.q_rows.index(1)
    assert cl[z_row] == cu[z_row] == -0.08
    run_row = o0 + blk.v_row0 + nlp.robot.nv
    assert cl[run_row] == cu[run_row] == 0.5


@pytest.mark.parametrize("text,expect", [("flat", Flat()), ("ramp:-0.1", Ramp(-0.1)), ("stairs:0.08", Stairs(0.08)),
                                         ("stairs:-0.1,0.4", Stairs(-0.1, w=0.4)),
                                         ("stairs:0.1,0.5,literal", Stairs(0.1, profile="literal"))])
def test_parse_terrain(text, expect):
    assert parse_terrain(text) == expect


@pytest.mark.parametrize("text,field", [("hill", "terrain"), ("ramp:abc", "terrain"), ("ramp:0.9", "alpha"),
                                        ("stairs:x", "terrain"), ("stairs:0.5", "h"), ("stairs:0.1,0.01", "w"),
                                        ("stairs:0.1,0.5,bumpy", "profile")])
def test_parse_terrain_errors_name_the_field(text, field):
    with pytest.raises(ValueError, match=field):
        parse_terrain(text)


@pytest.mark.parametrize("kw,field", [(dict(h=float("nan")), "h"), (dict(h=0.1, w=-1), "w"),
                                      (dict(h=0.1, w_front=0.6), "w_front"), (dict(h=0.1, sharpness=0.5), "sharpness"), (dict(h=0.1, offset=-1), "offset"),
                                      (dict(h=True), "h")])
def test_stairs_bad_input(kw, field):
    with pytest.raises(ValueError, match=field):
        Stairs(**kw)


#: the checks of the terrain's geometry and of the nodes; the checks on the motion between the
#: nodes (forward simulation, between-node dynamics) need the paper's nodes, which the flat fixture
#: gait covers: at these coarse nodes an interval is 0.1-0.2 s long
NODE_CHECKS = ("dynamics residual", "penetration", "riser clearance", "negative normal force",
               "friction cone excess", "periodicity (q)", "COT recomputed (rel)")


@pytest.mark.slow
@pytest.mark.parametrize("terrain,seeds,kw", [(Ramp(0.2), (1, 0, 3), {}),
                                              (Stairs(0.08), (1, 4, 0), dict(stance_rows_between_nodes=True,
                                                                             midpoint_samples=5))],
                         ids=repr)
def test_solved_gait_verifies_on_terrain(terrain, seeds, kw):
    """A solved gait on a ramp and on stairs at coarse nodes (9, 9, 9, 3): its node dynamics, no
    penetration of the sloped surface or of the real steps (soles included), periodicity with the
    terrain's rise, COT recomputed. Which seed converges depends on the CPU (the BLAS kernels change
    IPOPT's path), so each terrain has a short list of seeds: the first that converges and passes the
    node checks is checked, and one must. At these nodes the stairs need the stance rows between
    nodes and 5 clearance samples (a stance point drifts between nodes 0.1 s apart without them)."""
    from amber_opt import solve_gait, verify
    tried = []
    for seed in seeds:
        g = solve_gait(terrain, seed=seed, nodes=(9, 9, 9, 3), ipopt_options=dict(max_wall_time=200.0), **kw)
        rep = verify(g) if g.success else None
        ok = rep is not None and all(c.passed for c in rep.checks if c.name in NODE_CHECKS)
        tried.append(f"seed {seed}: {g.status}" + ("" if rep is None else f", node checks {ok}"))
        if ok:
            break
    else:
        pytest.fail(f"no seed of {seeds} gives a converged gait that passes the node checks on {terrain!r}: "
                    f"{'; '.join(tried)}")
    names = [c.name for c in rep.checks]
    assert "penetration" in names and "COT recomputed (rel)" in names and "forward simulation" in names
    assert ("riser clearance" in names) == isinstance(terrain, Stairs)
    # the periodic map advanced the base by the terrain's rise over the step
    dz = g.q[-1, 1] - g.q[0, 1]
    dx = g.q[-1, 0] - g.q[0, 0]
    assert dz == pytest.approx(terrain.step_slope * dx + terrain.step_height, abs=1e-6)
    if isinstance(terrain, Stairs):
        assert dx == pytest.approx(terrain.w, abs=1e-6)
        assert [st["status"] for st in g.stats["stages"]][-1] == "Solve_Succeeded"


def test_stairs_stages_sample_like_the_staircase(monkeypatch):
    """solve_gait on stairs: the planar stand-in solved first uses the staircase's between-node
    samples (9), not the planar default (5); an explicit count applies to both stages."""
    import amber_opt.solve as solve_mod
    from amber_opt import solve_gait
    seen = []
    real = solve_mod.GaitNLP

    def spy(terrain, **kw):
        nlp = real(terrain, **kw)
        seen.append((terrain.planar, nlp.settings.samples_between_nodes(terrain)))
        return nlp
    monkeypatch.setattr(solve_mod, "GaitNLP", spy)
    solve_gait(Stairs(0.08), seed=0, nodes=(5, 5, 5, 3), ipopt_options=dict(max_iter=1))
    assert seen == [(True, 9), (False, 9)]
    seen.clear()
    solve_gait(Stairs(0.08), seed=0, nodes=(5, 5, 5, 3), ipopt_options=dict(max_iter=1), midpoint_samples=5)
    assert seen == [(True, 5), (False, 5)]
    seen.clear()
    solve_gait(Ramp(0.1), seed=0, nodes=(5, 5, 5, 3), ipopt_options=dict(max_iter=1))
    assert seen == [(True, 5)]
