"""MuJoCo simulation: model agreement, events, falls, bad input."""
import dataclasses

import numpy as np
import pytest

pytest.importorskip("mujoco")

import amber_opt  # noqa: E402
from amber_opt.sim import ModelMismatch, PDController, check_agreement, simulate  # noqa: E402

pytestmark = pytest.mark.slow


def test_models_agree_at_the_nodes(gait):
    out = check_agreement(gait)
    assert out["max_rel"] < 1e-6 and len(out["per_node"]) == len(gait.t)


def test_a_wrong_model_is_caught(gait):
    wrong = dataclasses.replace(gait, u=-gait.u)
    with pytest.raises(ModelMismatch, match="node"):
        check_agreement(wrong)


def test_simulate_events_follow_the_sequence(gait):
    s = amber_opt.simulate(gait, steps=2, controller=PDController())
    assert isinstance(s, amber_opt.SimulationResult) and s.steps_completed >= 1
    assert s.agreement["max_rel"] < 1e-6 and s.real_time_factor > 0
    ev = [(p, k) for t, p, k in s.events if t > 0.05]  # after the initial settling
    first = {e: i for i, e in reversed(list(enumerate(ev)))}
    # Fig. 2: left heel lifts, right heel strikes, then the right toe strikes
    assert first[("l_heel", "liftoff")] < first[("r_heel", "touchdown")] < first[("r_toe", "touchdown")]
    assert set(s.tracking_error) == {"l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle"}
    assert s.q.shape[1] == 9 and len(s.t) == len(s.q) == len(s.u)


def test_zero_torques_fall(gait):
    limp = dataclasses.replace(gait, u=np.zeros_like(gait.u))
    s = simulate(limp, steps=3, controller=PDController(kp=0.0, kd=0.0), check=False)
    assert s.fell and s.reason and s.steps_completed < 3


def test_bad_input(gait):
    with pytest.raises(ValueError, match="steps"):
        simulate(gait, steps=0)
    other = dataclasses.replace(gait, q=gait.q[:, :7])
    with pytest.raises(ValueError, match="gait"):
        simulate(other, steps=1)
    with pytest.raises(ValueError, match="disturbance"):
        simulate(gait, steps=1, disturbance=dict(wind=3))
    with pytest.raises(ValueError, match="timestepp"):
        simulate(gait, steps=1, timestepp=0.001)


def test_default_controller_returns_the_plan_on_the_reference(gait):
    """OutputController (the default): at the reference state it gives the gait's own torques (the
    gait satisfies its dynamics, so tracking asks nothing more); off the reference it changes them,
    within the torque limit."""
    from amber_opt.sim import OutputController, Reference
    r = gait.robot()
    for k in (2, 5, len(gait.t) // 2):
        ctx = dict(ref=Reference(gait, r), robot=r, gait=gait, pin_data=r.model.createData())
        u = OutputController()(gait.t[k], gait.q[k], gait.v[k], ctx)
        assert np.abs(u - gait.u[k]).max() < 1e-3
        q = gait.q[k].copy(); q[4] += 0.05                      # stance knee off by 0.05 rad
        ctx = dict(ref=Reference(gait, r), robot=r, gait=gait, pin_data=r.model.createData())
        u2 = OutputController()(gait.t[k], q, gait.v[k], ctx)
        assert np.abs(u2 - gait.u[k]).max() > 0.1 and np.all(np.abs(u2) <= r.torque_limit + 1e-9)


def test_saturation_is_a_share_per_joint(gait):
    """Time at the torque limit: a share in [0, 1] per joint; a limit far below the plan's torques
    saturates (almost) always, one far above never."""
    low = simulate(gait, steps=1, check=False, torque_limit=1.0)
    high = simulate(gait, steps=1, check=False, torque_limit=1e4)
    assert set(low.saturation) == set(low.tracking_error)
    assert all(0.0 <= v <= 1.0 for v in low.saturation.values())
    assert max(low.saturation.values()) > 0.5
    assert max(high.saturation.values()) == 0.0
    assert "torque limit" in high.summary()


def test_walk_test_report(gait):
    from amber_opt.sim.validate import walk_test
    rep = walk_test(gait, steps=1, robust=True, robust_steps=1)
    assert rep.of == 1 and rep.steps <= 1 and rep.walks == (rep.steps >= 1 and not rep.reason)
    assert set(rep.trials) == {"push+5", "push-5", "mass+10%", "mass-10%"}
    rec = rep.as_record()
    assert rec["walks"] == rep.walks and rec["robust"] == rep.robust and 0.0 <= rec["sim_saturation"] <= 1.0
    limp = dataclasses.replace(gait, u=np.zeros_like(gait.u))
    bad = walk_test(limp, steps=3, controller=PDController(kp=0.0, kd=0.0))
    assert not bad.walks and bad.reason and bad.robust is None


def test_phase_never_stalls_when_the_hip_does(gait):
    """OutputController's phase: with the hip held at the step's start, min_phase_rate keeps the
    reference moving at that share of the clock (and carries it into the next step past the step's
    end); with 0 the phase stays frozen with the hip."""
    from amber_opt.sim import OutputController, Reference
    r = gait.robot()
    ref = Reference(gait, r)

    def phases(rate, times):
        ctx = dict(ref=ref, robot=r, gait=gait, pin_data=r.model.createData())
        ctrl = OutputController(min_phase_rate=rate)
        out = []
        for t in times:
            ctrl(t, gait.q[0], gait.v[0], ctx)
            out.append((ctx["ctrl_state"]["step"], ctx["ctrl_state"]["tau"]))
        return out
    times = [0.0, 0.1, 0.2, 0.3]
    frozen = phases(0.0, times)
    assert all(s == 0 and tau == pytest.approx(frozen[0][1]) for s, tau in frozen)
    moving = phases(0.5, times)
    assert [s for s, _ in moving] == [0] * 4
    assert np.allclose(np.diff([tau for _, tau in moving]), 0.05)
    late = phases(1.0, [0.0, ref.T + 0.1])
    assert late[-1][0] == 1 and late[-1][1] == pytest.approx(0.1 + late[0][1])


def test_loaded_point_rules(gait):
    """OutputController.loaded: "schedule" holds the reference domain's active points whatever the
    simulator says; "touching" those of them (or of the next domain) touching now; "latched" holds a
    point from its first touch while the schedule allows it, through the bounces of a strike, and
    releases it when the schedule lets it lift. An unknown rule is refused, naming the field."""
    from amber_opt.sim import OutputController, Reference
    r = gait.robot()
    ref = Reference(gait, r)
    sched = sorted(ref.active(0, 0))
    assert sched
    other = [c for c in range(r.nc) if c not in sched]

    def pins(rule, contacts, dom=0, st=None):
        ctx = dict(ref=ref, robot=r, contact=np.array(contacts))
        return OutputController(loaded=rule)._loaded_points(ref, r, 0, dom, ctx, {} if st is None else st)
    nothing = np.zeros(r.nc, bool)
    everything = np.ones(r.nc, bool)
    assert pins("schedule", nothing) == sched
    assert pins("touching", nothing) == [] and pins("latched", nothing) == []
    # touching everything: only the points the schedule allows (this domain or the next)
    nxt = set(ref.active(0, 1))
    allowed = sorted(set(sched) | nxt)
    assert pins("touching", everything) == allowed
    st = {}
    assert pins("latched", everything, st=st) == allowed
    assert pins("latched", nothing, st=st) == allowed      # a bounce keeps the latch
    assert pins("touching", nothing) == []
    # a point no longer allowed is released (domain 1 of step 0: the heel has lifted)
    later = pins("latched", nothing, dom=1, st=st)
    assert set(later) <= set(ref.active(0, 1)) | set(ref.active(0, 2))
    assert all(c not in later for c in other if c not in set(ref.active(0, 1)) | set(ref.active(0, 2)))
    with pytest.raises(ValueError, match="loaded"):
        OutputController(loaded="magic")


def test_contact_qp_keeps_the_forces_feasible(gait):
    """OutputController(contacts="qp"): on the reference it gives the plan's torques (the plan's
    forces are feasible); off it, the forces it counts on satisfy the dynamics with its torques,
    push (normal force >= force_min) and stay inside the friction cone, on every held point, where
    the active set would drop a point instead. Bad settings are refused, naming the field."""
    import pinocchio as pin

    from amber_opt.sim import OutputController, Reference
    r = gait.robot()
    mu = gait.settings["mu"]
    nvec = gait.terrain.frame()[1]
    tvec = np.array([nvec[1], -nvec[0]])
    rng = np.random.default_rng(7)
    binding = 0
    for k in (2, 5, len(gait.t) // 2, len(gait.t) - 3):
        ctx = dict(ref=Reference(gait, r), robot=r, gait=gait, pin_data=r.model.createData())
        u = OutputController(contacts="qp")(gait.t[k], gait.q[k], gait.v[k], ctx)
        assert np.abs(u - gait.u[k]).max() < 1e-3
        for _ in range(3):
            q = gait.q[k].copy(); v = gait.v[k].copy()
            q[3:] += rng.normal(0, 0.08, r.nq - 3); v[3:] += rng.normal(0, 0.8, r.nv - 3)
            ctrl = OutputController(contacts="qp", force_min=2.0)
            ctx = dict(ref=Reference(gait, r), robot=r, gait=gait, pin_data=r.model.createData())
            u = ctrl(gait.t[k], q, v, ctx)
            forces = ctx["ctrl_state"]["forces"]
            assert forces, "a stance point is held"
            for f in forces.values():
                assert f @ nvec >= 2.0 - 1e-6
                assert abs(f @ tvec) <= mu * (f @ nvec) + 1e-6
            # the torques, forces and accelerations it counted on satisfy M a + h = B u + J^T f
            d = r.model.createData()
            pin.computeAllTerms(r.model, d, q, v)
            M = np.triu(d.M) + np.triu(d.M, 1).T
            res = M @ ctx["ctrl_state"]["accel"] + d.nle
            res[r.actuated] -= u
            for c, f in forces.items():
                J = pin.getFrameJacobian(r.model, d, r.contact_frame_ids[c], pin.LOCAL_WORLD_ALIGNED)[[0, 2]]
                res -= J.T @ f
            assert np.abs(res).max() < 1e-6 * (1.0 + np.abs(d.nle).max())
            # the active set, at the same state: does it count on a force the QP would refuse?
            ctx2 = dict(ref=Reference(gait, r), robot=r, gait=gait, pin_data=r.model.createData())
            OutputController()(gait.t[k], q, v, ctx2)
            f2 = ctx2["ctrl_state"]["forces"]
            binding += (set(f2) != set(forces)
                        or any(f @ nvec < 2.0 or abs(f @ tvec) > mu * (f @ nvec) for f in f2.values()))
    assert binding >= 1, "no state where the QP's constraints matter: the test would not see them"
    for bad, field in ((dict(contacts="magic"), "contacts"), (dict(friction_margin=0.0), "friction_margin"),
                       (dict(force_min=-1.0), "force_min")):
        with pytest.raises(ValueError, match=field):
            OutputController(**bad)


def _replay(gait, **over):
    """A SimulationResult that retraces one step of ``gait`` exactly (no contact events) and falls
    at its end: the baseline the fall diagnosis finds nothing wrong with."""
    from amber_opt.sim import SimulationResult
    fields = dict(steps_completed=0, fell=True, reason="hip 0.30 m above the ground (< 0.45)",
                  t=gait.t.copy(), q=gait.q.copy(), v=gait.v.copy(), u=np.clip(gait.u, -60.0, 60.0),
                  events=[], cot=float("nan"), tracking_error={}, real_time_factor=1.0)
    fields.update(over)
    return SimulationResult(**fields)


def test_fall_cause_names_the_first_anomaly(gait):
    """fall_cause: nothing wrong on the retraced plan (the fall rule is the cause); a loaded toe
    that never touches while its heel does is "heel only"; a touchdown of a point the reference
    does not load, earlier, wins; a backward hip is "rolled back"; torques at the limit are
    "saturation"; a run that did not fall has no cause."""
    from amber_opt.sim import Reference
    from amber_opt.sim.diagnose import CAUSES, fall_cause
    r = gait.robot()
    ref = Reference(gait, r)
    names = list(r.contact_frames)
    base = fall_cause(_replay(gait), gait)
    assert base.cause == "fall rule" and "hip" in base.detail
    assert fall_cause(_replay(gait, fell=False), gait).cause == ""
    # the stance foot of the first domain: its toe is loaded, it never touches, its heel does
    toe = next(c for c in ref.active(0, 0) if names[c].endswith("toe"))
    heel = names[toe].replace("toe", "heel")
    d = fall_cause(_replay(gait, events=[(0.0, heel, "touchdown")]), gait)
    assert d.cause == "heel only" and d.detail.startswith(heel[0]) and d.cause in CAUSES
    # a point neither the first domain nor the second loads, touching down first
    nd = len(ref.seq.domains)
    free = [c for c in range(len(names)) if c not in set(ref.active(0, 0)) | set(ref.active(0, 1 % nd))]
    assert free, "the first domain leaves a point free"
    t_early = 0.5 * float(gait.t[np.nonzero(gait.domain == gait.domain[0])[0][-1]])
    d = fall_cause(_replay(gait, events=[(0.0, heel, "touchdown"), (t_early, names[free[0]], "touchdown")]), gait)
    assert [a[1] for a in d.anomalies][:1] == ["heel only"]  # from 0 s
    ev = [(0.2 * gait.t[-1], heel, "touchdown"), (0.1 * gait.t[-1], names[free[0]], "touchdown")]
    d = fall_cause(_replay(gait, events=sorted(ev)), gait)
    assert d.cause == "early touchdown" and names[free[0]] in d.detail
    # the hip moving backward from mid-step
    v = gait.v.copy(); k = len(v) // 2; v[k:, 0] = -0.6
    d = fall_cause(_replay(gait, v=v), gait)
    assert d.cause == "rolled back" and abs(d.anomalies[0][0] - gait.t[k]) < 1e-9
    # a joint at its limit for the whole step
    u = np.clip(gait.u, -60.0, 60.0); u[:, 1] = r.torque_limit[1]
    d = fall_cause(_replay(gait, u=u), gait)
    assert d.cause == "saturation" and r.joint_names[1] in d.detail
