"""Bipeds from example-robot-data reduced to the sagittal plane (amber_opt.robots): the planar
model against the full 3D one, its derivatives, the NLP's Jacobian on each, and load_robot."""
import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import test_model as tm
from amber_opt import Flat, GaitNLP
from amber_opt.robots import BIPEDS, BipedDescription, load_robot, sagittal_reduction
from fd import assert_close
from test_nlp import SMALL, check_jacobian

NAMES = sorted(BIPEDS)


@pytest.fixture(scope="module", params=NAMES)
def robot(request):
    return load_robot(request.param)


class FullModel:
    """The 3D biped on a free-flyer, posed by a planar configuration (the reduction's inverse)."""

    def __init__(self, name):
        desc = BIPEDS[name]
        red = sagittal_reduction(desc)
        from amber_opt.robots import robots_dir, _sagittal_frame
        self.model = pin.buildModelFromUrdf(str(robots_dir() / desc.urdf), pin.JointModelFreeFlyer())
        self.R0 = _sagittal_frame(desc.forward, desc.up)
        self.model.gravity = pin.Motion(self.R0.T @ np.array([0, 0, -9.81]), np.zeros(3))  # down is -up
        self.data = self.model.createData()
        self.red = red
        # the hip point in the root link's frame: the mean of the two hip joints at q = 0
        q = pin.neutral(self.model)
        pin.forwardKinematics(self.model, self.data, q)
        hips = [self.data.oMi[self.model.getJointId(desc.legs[s][0])].translation for s in ("l", "r")]
        self.hip = 0.5 * (hips[0] + hips[1])
        self.planar_joints = [red.joints[f"{s}_{r}"] for s in ("l", "r") for r in ("hip", "knee", "ankle")]

    def q(self, qp):
        """Full configuration of the planar one: the root link turned by pitch about the lateral axis."""
        m = self.model
        q = pin.neutral(m)
        Ry = pin.utils.rotate("y", qp[2])
        R = self.R0.T @ Ry @ self.R0  # world (URDF axes) rotation of the root link
        base = self.R0.T @ np.array([qp[0], 0.0, qp[1]])
        q[:3] = base - R @ self.hip
        q[3:7] = pin.Quaternion(R).coeffs()
        for k, jn in enumerate(self.planar_joints):
            q[m.joints[m.getJointId(jn)].idx_q] = self.red.signs[jn] * qp[3 + k]
        return q

    def v(self, qp, vp, h=1e-6):
        return pin.difference(self.model, self.q(qp - h * vp), self.q(qp + h * vp)) / (2 * h)


@pytest.mark.parametrize("name", NAMES)
def test_reduction_energies_match_the_full_model(name):
    """Kinetic and potential energy, COM and ankle positions of the planar model equal the full
    3D model's in the same posture and motion (joints outside the plane at zero)."""
    full, r = FullModel(name), load_robot(name)
    assert r.total_mass == pytest.approx(full.red.file_mass)
    rng = np.random.default_rng(7)
    for _ in range(4):
        qp = np.zeros(9)
        qp[:3] = rng.uniform(-0.5, 0.5), rng.uniform(0.6, 1.0), rng.uniform(-0.3, 0.3)
        qp[3:] = rng.uniform(np.maximum(r.q_lower[3:], -1), np.minimum(r.q_upper[3:], 1))
        vp = rng.normal(size=9)
        qf, vf = full.q(qp), full.v(qp, vp)
        kf = pin.computeKineticEnergy(full.model, full.data, qf, vf)
        kp = pin.computeKineticEnergy(r.model, r.model.createData(), qp, vp)
        assert kp == pytest.approx(kf, rel=1e-6)
        uf = pin.computePotentialEnergy(full.model, full.data, qf)
        up = pin.computePotentialEnergy(r.model, r.model.createData(), qp)
        assert up == pytest.approx(uf, rel=1e-9, abs=1e-6)
        cf = full.R0 @ pin.centerOfMass(full.model, full.data, qf)
        assert_close(r.com(qp), cf[[0, 2]], atol=1e-9, what="COM")
        d = r.model.createData()
        pin.forwardKinematics(r.model, d, qp)
        pin.forwardKinematics(full.model, full.data, qf)
        for s in ("l", "r"):
            jf = full.model.getJointId(BIPEDS[name].legs[s][2])
            pf = full.R0 @ full.data.oMi[jf].translation
            assert_close(d.oMi[r.model.getJointId(f"{s}_ankle")].translation[[0, 2]], pf[[0, 2]], atol=1e-9,
                         what=f"{s} ankle")


@pytest.mark.parametrize("name", NAMES)
def test_reduction_mass_matrix_and_gravity_match(name):
    """M and the gravity torques of the planar model are the full model's projected with the
    map's Jacobian (M_p = J^T M J, g_p = J^T g): the same Lagrangian, hence the same dynamics."""
    full, r = FullModel(name), load_robot(name)
    rng = np.random.default_rng(3)
    qp = np.zeros(9)
    qp[:3] = 0.1, 0.9, 0.2
    qp[3:] = rng.uniform(np.maximum(r.q_lower[3:], -1), np.minimum(r.q_upper[3:], 1))
    J = np.stack([full.v(qp, e) for e in np.eye(9)], 1)
    qf = full.q(qp)
    Mf = pin.crba(full.model, full.data, qf)
    Mf = np.triu(Mf) + np.triu(Mf, 1).T
    Mp = pin.crba(r.model, r.model.createData(), qp)
    Mp = np.triu(Mp) + np.triu(Mp, 1).T
    assert_close(Mp, J.T @ Mf @ J, rtol=1e-6, atol=1e-7, what="M")
    gf = pin.computeGeneralizedGravity(full.model, full.data, qf)
    gp = pin.computeGeneralizedGravity(r.model, r.model.createData(), qp)
    assert_close(gp, J.T @ gf, rtol=1e-6, atol=1e-6, what="gravity")


def test_reduction_signs_and_contacts():
    """Human: the hip and ankle axes point right (angles negated), the knee's left; the sole's
    points lie under the ankle, heel behind and toe ahead; limits map with the sign."""
    red = sagittal_reduction(BIPEDS["human"])
    assert red.signs["left_hip_Z"] == -1 and red.signs["left_knee_Z"] == 1 and red.signs["left_ankle_Z"] == -1
    for s in ("l", "r"):
        heel, toe = red.contact_points[s]["heel"], red.contact_points[s]["toe"]
        assert heel[0] < -0.03 and toe[0] > 0.15 and heel[1] == toe[1] < -0.03
    r = load_robot("human")
    # knee 0..pi in the URDF stays 0..pi (flexion > 0); hip -60..180 deg becomes -180..60 (flexion < 0)
    k, h = r.joint_names.index("l_knee") + 3, r.joint_names.index("l_hip") + 3
    assert r.q_lower[k] == pytest.approx(0) and r.q_upper[k] == pytest.approx(3.14159)
    assert r.q_lower[h] == pytest.approx(-3.14159) and r.q_upper[h] == pytest.approx(1.047196667)
    assert list(r.torque_limit) == [185, 130, 126, 185, 130, 126]
    # standing on the soles: the hip is a leg's length up
    assert 0.9 < r.standing_hip_height() < 1.0


def test_reduction_refuses_what_does_not_fit(tmp_path):
    d = BIPEDS["human"]
    with pytest.raises(ValueError, match="left_hip_X.*lateral axis"):
        sagittal_reduction(BipedDescription(**{**d.__dict__, "legs": {"l": ("left_hip_X", "left_knee_Z",
                                                                          "left_ankle_Z"), "r": d.legs["r"]}}))
    with pytest.raises(ValueError, match="no joint named 'nope'"):
        sagittal_reduction(BipedDescription(**{**d.__dict__, "legs": {"l": ("nope", "a", "b"), "r": d.legs["r"]}}))
    with pytest.raises(ValueError, match="forward and up"):
        sagittal_reduction(BipedDescription(**{**d.__dict__, "up": "up"}))
    with pytest.raises(ValueError, match="unknown robot 'bolt'"):
        load_robot("bolt")


@pytest.mark.parametrize("seed", tm.SEEDS[:2])
def test_dynamics_derivatives(robot, seed):
    tm.test_dynamics_derivatives(robot, seed)


@pytest.mark.parametrize("seed", tm.SEEDS[:2])
def test_contact_kinematics_derivatives(robot, seed):
    tm.test_contact_kinematics_derivatives(robot, seed)


@pytest.mark.parametrize("seed", tm.SEEDS[:2])
def test_impact_and_com_derivatives(robot, seed):
    tm.test_impact_and_com_derivatives(robot, seed)


@pytest.mark.parametrize("seed", tm.SEEDS[:2])
def test_contact_acceleration_derivatives(robot, seed):
    tm.test_contact_acceleration_derivatives(robot, seed)


def test_nlp_jacobian_fd(robot):
    nlp = GaitNLP(Flat(), nodes=SMALL, robot=robot)
    check_jacobian(nlp, nlp.random_guess(0, "uniform"))


def test_reduced_robot_round_trips_through_its_spec(robot):
    from amber_opt.model import robot_from_spec
    r2 = robot_from_spec(robot.spec)
    assert r2.name == robot.name and r2.total_mass == pytest.approx(robot.total_mass)
    q = np.zeros(9); q[1] = 0.9; q[3:] = 0.1
    assert_close(r2.contact_positions(q), robot.contact_positions(q), atol=1e-12)


def _renamed_amber(order):
    """AMBER 3 with its contact frames renamed (LH, LT, RH, RT) and listed in ``order``."""
    from amber_opt import RobotModel, amber3
    names = dict(l_heel="LH", l_toe="LT", r_heel="RH", r_toe="RT")
    text = amber3.amber3_urdf()
    for a, b in names.items():
        text = text.replace(f'"{a}"', f'"{b}"').replace(f'"{a}_joint"', f'"{b}_joint"')
    return RobotModel.from_urdf(text, order, amber3.ACTUATED_JOINTS,
                                [("l_hip", "r_hip"), ("l_knee", "r_knee"), ("l_ankle", "r_ankle")],
                                [("LH", "RH"), ("LT", "RT")], total_mass=amber3.PAPER_MASS, name="renamed")


def test_contact_names_are_the_robots():
    """A robot's own contact names take the heel-toe sequence's roles (the default anchor too);
    points that do not fit the sequence are refused with what the robot has."""
    from amber_opt.hybrid import sequence_for
    r = _renamed_amber(["LH", "LT", "RH", "RT"])
    seq = sequence_for(r)
    assert seq.contact_names == ("LH", "LT", "RH", "RT") and seq.domains[1].active == ("LT",)
    assert seq.transitions[1].strike == ("RH",)
    nlp = GaitNLP(Flat(), nodes=SMALL, robot=r)
    assert nlp.settings.anchor == "LT"
    ref = GaitNLP(Flat(), nodes=SMALL)
    x = ref.random_guess(0, "uniform")
    assert np.array_equal(nlp.constraints_all(x), ref.constraints_all(x))
    with pytest.raises(ValueError, match=r"robot: 'renamed' has the contact points \['LH', 'RH', 'LT', 'RT'\]"):
        GaitNLP(Flat(), nodes=SMALL, robot=_renamed_amber(["LH", "RH", "LT", "RT"]))


def test_a_3d_biped_from_a_json_file(tmp_path):
    """A JSON file with legs is a 3D URDF to reduce (the docs' bring-your-own-biped route); the
    robot equals the named one; a field it does not know is refused by name."""
    import json
    import shutil
    from amber_opt.robots import robots_dir
    src = robots_dir() / "human_description"
    shutil.copytree(src, tmp_path / "human_description")
    d = BIPEDS["human"]
    (tmp_path / "me.json").write_text(json.dumps(dict(urdf="human_description/robots/human.urdf",
                                                      legs=d.legs, feet=d.feet, forward="+x", up="+y")))
    mine, ref = load_robot(tmp_path / "me.json"), load_robot("human")
    assert mine.name == "me" and mine.total_mass == pytest.approx(ref.total_mass)
    q = np.zeros(9); q[1] = 0.9; q[3:] = 0.2
    assert_close(mine.contact_positions(q), ref.contact_positions(q), atol=1e-12)
    (tmp_path / "bad.json").write_text(json.dumps(dict(urdf="x.urdf", legs=d.legs, feet=d.feet, knees=1)))
    with pytest.raises(ValueError, match=r"has unknown fields \['knees'\]"):
        load_robot(tmp_path / "bad.json")


def test_a_robots_own_settings_sit_under_the_callers(tmp_path):
    """The human model carries HUMAN_SETTINGS: GaitNLP and a sweep store's identity take them,
    an explicit setting wins, they survive the robot's spec; AMBER 3 has none; a biped file's
    settings are checked by name."""
    import json
    from amber_opt.experiments.store import store_identity
    from amber_opt.model import robot_from_spec
    from amber_opt.robots import HUMAN_SETTINGS
    h = load_robot("human")
    assert h.settings == HUMAN_SETTINGS and load_robot("amber3").settings == {}
    assert GaitNLP(Flat(), nodes=SMALL, robot=load_robot("g1")).settings.d_min == 0.7
    s = GaitNLP(Flat(), nodes=SMALL, robot=h).settings
    assert s.swing_clearance == 0.02 and tuple(s.swing_window) == (0.05, 0.95)
    s = GaitNLP(Flat(), nodes=SMALL, robot=h, swing_clearance=0.0).settings
    assert s.swing_clearance == 0.0 and tuple(s.swing_window) == (0.05, 0.95)
    assert GaitNLP(Flat(), nodes=SMALL).settings.swing_clearance == 0.0
    r2 = robot_from_spec(json.loads(json.dumps(h.spec)))
    assert GaitNLP(Flat(), nodes=SMALL, robot=r2).settings.swing_clearance == 0.02
    ident = store_identity(Flat(), 0, SMALL, "rand", {}, {}, robot=h)
    assert ident["nlp"]["swing_clearance"] == 0.02 and ident["nlp"]["swing_window"] == [0.05, 0.95]
    d = BIPEDS["human"]
    (tmp_path / "b.json").write_text(json.dumps(dict(urdf="x.urdf", legs=d.legs, feet=d.feet, settings=[1])))
    with pytest.raises(ValueError, match="settings: expected an object"):
        load_robot(tmp_path / "b.json")
    for bad, match in (({"swing_clearance": -1}, "swing_clearance"), ({"nope": 1}, "nope")):
        r = dataclasses.replace(h, settings=bad)      # the NLP names a bad one when it takes it
        with pytest.raises((ValueError, TypeError), match=match):
            GaitNLP(Flat(), nodes=SMALL, robot=r)


def test_a_far_from_converged_gait_is_a_result_not_an_error():
    """Two iterations on the human model leave a wild iterate; the forward simulation of verify's
    motion checks diverges on it. The solve still returns a GaitResult with IPOPT's status, and
    the check fails with an infinite gap that says where (it raised LinAlgError before)."""
    from amber_opt import solve_gait, verify
    g = solve_gait(Flat(), robot=load_robot("human"), ipopt_options=dict(max_iter=2), refine=0)
    assert not g.success and g.status == "Maximum_Iterations_Exceeded"
    fwd = next(c for c in verify(g).checks if c.name == "forward simulation")
    assert not fwd.passed and (fwd.value == np.inf or fwd.value > 0.02)
