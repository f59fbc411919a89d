"""Model layer: URDF, mass scaling, relabelling and every per-node derivative."""
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from amber_opt import NodeTerms, load_amber3
from amber_opt import amber3
from fd import assert_close, jac_fd

ROOT = Path(__file__).resolve().parents[1]
SEEDS = [0, 1, 2, 3]


@pytest.fixture(scope="module")
def robot():
    return load_amber3()


def random_state(robot, seed):
    rng = np.random.default_rng(seed)
    q = np.zeros(robot.nq)
    q[0], q[1], q[2] = rng.uniform(-0.5, 0.5), rng.uniform(0.6, 0.9), rng.uniform(-0.15, 0.15)
    q[3:] = rng.uniform(robot.q_lower[3:], robot.q_upper[3:])
    v = rng.normal(size=robot.nv)
    a = rng.normal(size=robot.nv) * 5
    u = rng.normal(size=robot.nu) * 20
    f = rng.normal(size=(robot.nc, 2)) * 100
    return q, v, a, u, f


def test_committed_urdf_is_generated_one():
    assert (ROOT / "models" / "amber3.urdf").read_text() == amber3.amber3_urdf()


def test_urdf_parses_standalone():
    m = pin.buildModelFromUrdf(str(ROOT / "models" / "amber3.urdf"))
    assert m.nq == 6
    names = [f.name for f in m.frames]
    for c in amber3.CONTACT_FRAMES:
        assert c in names
    assert sum(i.mass for i in m.inertias) == pytest.approx(amber3.FILE_MASS)


@pytest.mark.parametrize("mass", [None, 33.4, 50.0])
def test_mass_scaling(mass):
    r = load_amber3(total_mass=mass)
    total = sum(i.mass for i in r.model.inertias)
    assert total == pytest.approx(28.181 if mass is None else mass)
    assert r.total_mass == pytest.approx(total)


def test_bad_mass():
    with pytest.raises(ValueError, match="total_mass"):
        load_amber3(total_mass=-1)


def test_fields_and_geometry(robot):
    assert robot.nq == robot.nv == 9
    assert robot.contact_frames == ("l_heel", "l_toe", "r_heel", "r_toe")
    assert list(robot.actuated) == [3, 4, 5, 6, 7, 8]
    assert robot.standing_hip_height() == pytest.approx(0.8636)
    p = robot.contact_positions(np.zeros(9))
    assert_close(p[0], [-0.0508, -0.8636]); assert_close(p[1], [0.1524, -0.8636])
    assert np.all(robot.torque_limit == 71.5)


def test_sign_conventions(robot):
    q = np.zeros(9)
    q[3] = -0.3  # left hip flexion: the left foot moves forward
    assert robot.contact_positions(q)[1, 0] > 0.1524
    q = np.zeros(9); q[5] = 0.3  # left ankle plantarflexion: the toe goes down
    p = robot.contact_positions(q)
    assert p[1, 1] < p[0, 1]
    q = np.zeros(9); q[4] = 0.5  # knee flexion lifts the foot
    assert robot.contact_positions(q)[0, 1] > -0.8636


def test_relabel(robot):
    R = robot.relabel
    rng = np.random.default_rng(0)
    q = rng.normal(size=9); u = rng.normal(size=6); c = rng.normal(size=(4, 2))
    assert_close(R.q(R.q(q)), q); assert_close(R.u(R.u(u)), u); assert_close(R.contacts(R.contacts(c)), c)
    assert_close(R.q(q)[3:6], q[6:9]); assert_close(R.q(q)[:3], q[:3])
    assert list(R.contact_perm) == [2, 3, 0, 1]
    # the relabelled configuration puts the old right foot where the left was
    assert_close(robot.contact_positions(R.q(q)), robot.contact_positions(q)[[2, 3, 0, 1]])


@pytest.mark.parametrize("seed", SEEDS)
def test_dynamics_derivatives(robot, seed):
    q, v, a, u, f = random_state(robot, seed)
    T, T2 = NodeTerms(robot), NodeTerms(robot)
    T.calc(q, v, a, u, f)
    r = lambda qq, vv, aa, uu, ff: T2.calc(qq, vv, aa, uu, ff).res.copy()
    assert_close(T.d_q, jac_fd(lambda x: r(x, v, a, u, f), q), what="dres/dq")
    assert_close(T.d_v, jac_fd(lambda x: r(q, x, a, u, f), v), what="dres/dv")
    assert_close(T.d_a, jac_fd(lambda x: r(q, v, x, u, f), a), what="dres/da")
    assert_close(T.d_u, jac_fd(lambda x: r(q, v, a, x, f), u), what="dres/du")
    for c in range(robot.nc):
        def rf(x, c=c):
            ff = f.copy(); ff[c] = x
            return r(q, v, a, u, ff)
        assert_close(T.d_f[c], jac_fd(rf, f[c]), what=f"dres/df[{c}]")
    # the residual itself: rnea - B u - sum J^T f
    J = [pin.computeFrameJacobian(robot.model, robot.model.createData(), q, fid,
                                  pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[[0, 2]] for fid in robot.contact_frame_ids]
    ref = pin.rnea(robot.model, robot.model.createData(), q, v, a) - robot.B @ u - sum(Jc.T @ fc for Jc, fc in zip(J, f))
    assert_close(T.res, ref, what="residual")


@pytest.mark.parametrize("seed", SEEDS)
def test_contact_kinematics_derivatives(robot, seed):
    q, v, a, u, f = random_state(robot, seed)
    T, T2 = NodeTerms(robot), NodeTerms(robot)
    T.calc(q, v, a, u, f)
    for c in range(robot.nc):
        assert_close(T.J[c], jac_fd(lambda x: T2.calc(x, v, a, u, f).pos[c].copy(), q), what=f"dpos/dq[{c}]")
        assert_close(T.dvel_dq[c], jac_fd(lambda x: T2.calc(x, v, a, u, f).vel[c].copy(), q), what=f"dvel/dq[{c}]")
        assert_close(T.J[c], jac_fd(lambda x: T2.calc(q, x, a, u, f).vel[c].copy(), v), what=f"dvel/dv[{c}]")


@pytest.mark.parametrize("seed", SEEDS)
def test_impact_and_com_derivatives(robot, seed):
    q, v, a, u, f = random_state(robot, seed)
    rng = np.random.default_rng(100 + seed)
    dv = rng.normal(size=9)
    imp = {1: rng.normal(size=2) * 5, 2: rng.normal(size=2) * 5}
    T, T2 = NodeTerms(robot), NodeTerms(robot)
    res, dq, M, dF = T.impact(q, dv, imp)
    Mref = pin.crba(robot.model, robot.model.createData(), q)
    Mref = np.triu(Mref) + np.triu(Mref, 1).T
    assert_close(M, Mref, what="M")
    assert_close(dq, jac_fd(lambda x: T2.impact(x, dv, imp)[0], q), what="impact d/dq")
    assert_close(M, jac_fd(lambda x: T2.impact(q, x, imp)[0], dv), what="impact d/ddv")
    for c in imp:
        def rF(x, c=c):
            d = dict(imp); d[c] = x
            return T2.impact(q, dv, d)[0]
        assert_close(dF[c], jac_fd(rF, imp[c]), what=f"impact d/dF[{c}]")
    cx, g = T.com_x(q)
    assert cx == pytest.approx(robot.com(q)[0])
    assert_close(g, jac_fd(lambda x: np.array([T2.com_x(x)[0]]), q)[0], what="com gradient")


def test_generic_urdf_builder():
    """Another planar chain plugs in through from_urdf (here AMBER with the file masses)."""
    from amber_opt import RobotModel
    r = RobotModel.from_urdf(str(ROOT / "models" / "amber3.urdf"), amber3.CONTACT_FRAMES, amber3.ACTUATED_JOINTS,
                             [("l_hip", "r_hip"), ("l_knee", "r_knee"), ("l_ankle", "r_ankle")],
                             [("l_heel", "r_heel"), ("l_toe", "r_toe")])
    assert r.total_mass == pytest.approx(28.181)
    with pytest.raises(ValueError, match="contact_frames"):
        RobotModel.from_urdf(amber3.amber3_urdf(), ["nope"], amber3.ACTUATED_JOINTS, [], [])


@pytest.mark.parametrize("seed", SEEDS)
def test_contact_acceleration_derivatives(robot, seed):
    q, v, a, u, f = random_state(robot, seed)
    T, T2 = NodeTerms(robot, with_acceleration=True), NodeTerms(robot, with_acceleration=True)
    T.calc(q, v, a, u, f)
    for c in range(robot.nc):
        acc = lambda qq, vv, aa: T2.calc(qq, vv, aa, u, f).acc[c].copy()
        assert_close(T.dacc_dq[c], jac_fd(lambda x: acc(x, v, a), q), what=f"dacc/dq[{c}]")
        assert_close(T.dacc_dv[c], jac_fd(lambda x: acc(q, x, a), v), what=f"dacc/dv[{c}]")
        assert_close(T.J[c], jac_fd(lambda x: acc(q, v, x), a), what=f"dacc/da[{c}]")
        assert_close(T.dvel_dq[c], jac_fd(lambda x: T2.calc(x, v, a, u, f).vel[c].copy(), q), what=f"dvel/dq[{c}]")


def test_robot_file(tmp_path):
    """load_robot_file: a JSON description of a URDF robot; relative URDF paths from the JSON's
    folder; --mass wins over the file's; errors name robot and the field."""
    import json
    from amber_opt.model import load_robot_file
    r = load_robot_file(ROOT / "models" / "amber3_robot.json")
    assert r.total_mass == pytest.approx(33.4) and list(r.contact_frames) == list(amber3.CONTACT_FRAMES)
    assert load_robot_file(ROOT / "models" / "amber3_robot.json", total_mass=30.0).total_mass == pytest.approx(30.0)
    d = json.loads((ROOT / "models" / "amber3_robot.json").read_text())
    bad = tmp_path / "r.json"
    bad.write_text(json.dumps(dict(d, urdf="missing.urdf")))
    with pytest.raises(ValueError, match="robot: urdf 'missing.urdf' not found"):
        load_robot_file(bad)
    bad.write_text(json.dumps({k: v for k, v in d.items() if k != "leg_swap"}))
    with pytest.raises(ValueError, match="robot: .*lacks leg_swap"):
        load_robot_file(bad)
    bad.write_text(json.dumps(dict(d, colour="red")))
    with pytest.raises(ValueError, match="unknown fields \\['colour'\\]"):
        load_robot_file(bad)
    with pytest.raises(ValueError, match="robot: no such file"):
        load_robot_file(tmp_path / "nope.json")
