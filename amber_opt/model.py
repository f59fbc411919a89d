"""Robot model layer: a planar biped on a floating base, built with Pinocchio.

Conventions (one place for all of them)
---------------------------------------
* World frame: x forward, z up, y to the robot's left; the model lives in the
  x-z plane and every revolute joint turns about +y.
* Generalised coordinates, ``nq = nv = 9`` for AMBER 3::

      q = [x, z, pitch, l_hip, l_knee, l_ankle, r_hip, r_knee, r_ankle]

  ``x, z`` is the world position of the hip axis (the torso frame origin) and
  ``pitch`` the torso's rotation about +y. The floating base is Pinocchio's
  composite root joint (PX, PZ, RY), added at load time; the URDF is fixed-base.
* Signs (rotation about +y turns +x towards -z):
  torso pitch > 0 leans the torso forward; hip < 0 is flexion (thigh swings
  forward), hip > 0 extension; knee > 0 is flexion; ankle > 0 is
  plantarflexion (toe down), ankle < 0 dorsiflexion.
* Zero configuration: torso upright, legs straight down, feet flat; then the
  hip is ``STANDING_HIP_HEIGHT = 0.8636 m`` above the soles.
* Contact points, in this order: left heel, left toe, right heel, right toe.
* x = 0 is where the NLP anchors the stance toe at the first node of the gait
  (the paper's "origin at the toe of the trailing leg", Sec. IV-B); the model
  itself has no preferred x.
* Actuated joints (the order of ``u``): l_hip, l_knee, l_ankle, r_hip, r_knee,
  r_ankle.

Nothing here is AMBER-specific except :func:`load_amber3`: any URDF of a
planar chain whose joints all rotate about +y can be wrapped by
:meth:`RobotModel.from_urdf` with its contact frames, actuated joints and leg
swap.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import pinocchio as pin

from . import amber3

BASE_DOFS = 3  # x, z, pitch


@dataclass(frozen=True)
class Relabel:
    """The leg swap used by the periodic map (Eq. 8).

    ``q_perm``/``v_perm`` and ``u_perm`` are permutations: ``relabelled[i] =
    original[perm[i]]``. ``contact_perm`` does the same for the contact order.
    Applying a relabelling twice is the identity.
    """

    q_perm: np.ndarray
    u_perm: np.ndarray
    contact_perm: np.ndarray

    @property
    def v_perm(self) -> np.ndarray:
        return self.q_perm

    def q(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(q)[..., self.q_perm]

    def v(self, v: np.ndarray) -> np.ndarray:
        return np.asarray(v)[..., self.q_perm]

    def u(self, u: np.ndarray) -> np.ndarray:
        return np.asarray(u)[..., self.u_perm]

    def contacts(self, c: np.ndarray) -> np.ndarray:
        """Permute an array whose first axis (after batch) is the contact order."""
        c = np.asarray(c)
        return c[self.contact_perm] if c.ndim == 1 or c.shape[0] == len(self.contact_perm) else c[:, self.contact_perm]



@dataclass
class RobotModel:
    """A planar biped: Pinocchio model on a (PX, PZ, RY) base plus metadata.

    Attributes
    ----------
    model : pinocchio.Model
        With gravity (0, 0, -9.81).
    model_no_gravity : pinocchio.Model
        The same model with zero gravity (impact map: ``rnea(q, 0, dv) = M dv``).
    contact_frames : tuple of str
        Contact frame names, in the order used everywhere (forces, modes).
    contact_frame_ids : tuple of int
    contact_body : tuple of int
        Index of the rigid body (Pinocchio joint id) carrying each contact point;
        points on the same body form a foot.
    actuated : np.ndarray
        Indices into v of the actuated joints, in the order of ``u``.
    relabel : Relabel
    total_mass : float
    q_lower, q_upper : np.ndarray
        Position limits (base x, z and pitch unbounded here; the NLP bounds them).
    velocity_limit : np.ndarray
        Joint speed limits (rad/s), inf for the base.
    torque_limit : np.ndarray
        |u| bound per actuator (N m).
    name : str
    spec : dict
        What rebuilds this model (:func:`robot_from_spec`), JSON-serialisable:
        ``{"loader": "amber3", "total_mass": m}`` or ``{"loader": "urdf", ...}``
        with the arguments of :meth:`from_urdf`. Results record it.
    settings : dict
        NLP settings this robot is solved with unless the caller sets them (its measured
        recommendations, :class:`amber_opt.robots.BipedDescription`); empty for AMBER 3, whose
        values are the defaults. :class:`~amber_opt.nlp.GaitNLP` puts them under the caller's.
    """

    model: pin.Model
    model_no_gravity: pin.Model
    contact_frames: tuple
    contact_frame_ids: tuple
    contact_body: tuple
    actuated: np.ndarray
    relabel: Relabel
    total_mass: float
    q_lower: np.ndarray
    q_upper: np.ndarray
    velocity_limit: np.ndarray
    torque_limit: np.ndarray
    name: str = "robot"
    urdf: str = field(default="", repr=False)
    spec: dict = field(default_factory=dict, repr=False)
    settings: dict = field(default_factory=dict, repr=False)

    # ------------------------------------------------------------------ build
    @classmethod
    def from_urdf(
        cls,
        urdf: str | Path,
        contact_frames: Sequence[str],
        actuated_joints: Sequence[str],
        leg_swap: Sequence[tuple[str, str]],
        contact_swap: Sequence[tuple[str, str]],
        total_mass: float | None = None,
        torque_limit: float | Sequence[float] = amber3.TORQUE_LIMIT,
        name: str | None = None,
        settings: dict | None = None,
    ) -> "RobotModel":
        """Build from a fixed-base URDF (path or XML text) of a planar chain.

        Parameters
        ----------
        urdf : str or Path
            URDF file path, or its XML text.
        contact_frames : sequence of str
            Frame names of the contact points.
        actuated_joints : sequence of str
            Joint names in the order of ``u``.
        leg_swap : sequence of (str, str)
            Joint name pairs exchanged by the relabelling.
        contact_swap : sequence of (str, str)
            Contact frame pairs exchanged by the relabelling.
        total_mass : float or None
            Scale every mass and inertia uniformly to this total; None keeps
            the file's masses.
        settings : dict or None
            NLP settings this robot is solved with unless told otherwise (:attr:`settings`).
        """
        text = str(urdf)
        if not text.lstrip().startswith("<"):
            text = Path(urdf).read_text()
        model = _planar_base_model(text)
        if model.nq != model.nv:
            raise ValueError(f"urdf: only planar chains of revolute joints are supported (nq={model.nq}, nv={model.nv})")
        for jid in range(BASE_DOFS + 1, model.njoints):
            if model.joints[jid].shortname() != "JointModelRY":
                raise ValueError(
                    f"urdf: joint {model.names[jid]!r} is {model.joints[jid].shortname()}; "
                    "every joint must be revolute about +y")
        file_mass = sum(inert.mass for inert in model.inertias)
        if total_mass is not None:
            if not np.isfinite(total_mass) or total_mass <= 0:
                raise ValueError(f"total_mass: must be a positive number, got {total_mass!r}")
            s = total_mass / file_mass
            for i in range(len(model.inertias)):
                I = model.inertias[i]
                model.inertias[i] = pin.Inertia(I.mass * s, I.lever.copy(), I.inertia * s)
        mass = sum(inert.mass for inert in model.inertias)
        model_ng = model.copy()
        model_ng.gravity = pin.Motion.Zero()

        def fid(n):
            if not model.existFrame(n):
                raise ValueError(f"contact_frames: no frame named {n!r} in the URDF")
            return model.getFrameId(n)

        cids = tuple(fid(n) for n in contact_frames)
        bodies = tuple(int(model.frames[i].parentJoint) for i in cids)

        def vidx(n):
            if not model.existJointName(n):
                raise ValueError(f"actuated_joints: no joint named {n!r} in the URDF")
            return model.joints[model.getJointId(n)].idx_v

        act = np.array([vidx(n) for n in actuated_joints], dtype=int)
        perm = np.arange(model.nv)
        for a, b in leg_swap:
            ia, ib = vidx(a), vidx(b)
            perm[ia], perm[ib] = ib, ia
        cperm = np.arange(len(contact_frames))
        names = list(contact_frames)
        for a, b in contact_swap:
            ia, ib = names.index(a), names.index(b)
            cperm[ia], cperm[ib] = ib, ia
        uperm = np.array([list(act).index(perm[i]) for i in act], dtype=int)
        relabel = Relabel(q_perm=perm, u_perm=uperm, contact_perm=cperm)

        qlo = np.full(model.nq, -np.inf)
        qhi = np.full(model.nq, np.inf)
        qlo[BASE_DOFS:] = model.lowerPositionLimit[BASE_DOFS:]
        qhi[BASE_DOFS:] = model.upperPositionLimit[BASE_DOFS:]
        vlim = np.full(model.nv, np.inf)
        vlim[BASE_DOFS:] = model.velocityLimit[BASE_DOFS:]
        tl = np.broadcast_to(np.asarray(torque_limit, dtype=float), (len(act),)).copy()
        return cls(model=model, model_no_gravity=model_ng, contact_frames=tuple(contact_frames),
                   contact_frame_ids=cids, contact_body=bodies, actuated=act, relabel=relabel,
                   total_mass=float(mass), q_lower=qlo, q_upper=qhi, velocity_limit=vlim,
                   torque_limit=tl, name=name or model.name, urdf=text, settings=dict(settings or {}),
                   spec=dict(loader="urdf", urdf=text, contact_frames=list(contact_frames),
                             actuated_joints=list(actuated_joints), leg_swap=[list(p) for p in leg_swap],
                             contact_swap=[list(p) for p in contact_swap], total_mass=total_mass,
                             torque_limit=tl.tolist(), name=name,
                             **({"settings": json.loads(json.dumps(settings))} if settings else {})))

    # ------------------------------------------------------------ properties
    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def nu(self) -> int:
        return len(self.actuated)

    @property
    def nc(self) -> int:
        return len(self.contact_frames)

    @property
    def B(self) -> np.ndarray:
        """Actuation matrix (nv x nu): tau = B u."""
        B = np.zeros((self.nv, self.nu))
        B[self.actuated, np.arange(self.nu)] = 1.0
        return B

    @property
    def weight(self) -> float:
        """m g (N)."""
        return self.total_mass * float(np.linalg.norm(self.model.gravity.linear))

    def neutral(self) -> np.ndarray:
        return np.zeros(self.nq)

    @property
    def feet(self) -> list:
        """(c1, c2) index pairs of contact points on one body (heel, toe of each foot)."""
        b = self.contact_body
        return [(c1, c2) for c2 in range(len(b)) for c1 in range(c2) if b[c1] == b[c2]]

    def contact_positions(self, q: np.ndarray) -> np.ndarray:
        """World (x, z) of every contact point, shape (nc, 2)."""
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, np.asarray(q, float))
        return np.array([data.oMf[i].translation[[0, 2]] for i in self.contact_frame_ids])

    def com(self, q: np.ndarray) -> np.ndarray:
        data = self.model.createData()
        return pin.centerOfMass(self.model, data, np.asarray(q, float))[[0, 2]].copy()

    @property
    def joint_names(self) -> list:
        """Names of the joints after the planar base, in the order of q[3:]."""
        return [self.model.names[j] for j in range(BASE_DOFS + 1, self.model.njoints)]

    def standing_hip_height(self) -> float:
        """Hip height above the soles in the zero configuration."""
        return float(-self.contact_positions(self.neutral())[:, 1].min())

    def summary(self) -> str:
        lines = [
            f"robot            {self.name}",
            f"total mass       {self.total_mass:.3f} kg",
            f"dofs             nq = {self.nq}, nv = {self.nv} (planar base x, z, pitch + {self.nv - BASE_DOFS} joints)",
            "actuated         "
            + ", ".join(n for n in self._actuated_names()),
            f"contact frames   {', '.join(self.contact_frames)}",
            f"standing hip     {self.standing_hip_height():.4f} m",
            f"torque limit     {self.torque_limit.max():g} N m",
        ]
        if self.settings:
            lines.append("own settings     " + ", ".join(f"{k} {v}" for k, v in self.settings.items())
                         + " (under any given)")
        return "\n".join(lines)

    def _actuated_names(self):
        by_v = {self.model.joints[j].idx_v: self.model.names[j] for j in range(1, self.model.njoints)}
        return [by_v[i] for i in self.actuated]


def _planar_base_model(urdf_text: str) -> pin.Model:
    """The URDF's tree on a planar floating base of three serial joints.

    x (PX) -> z (PZ) -> pitch (RY) -> URDF root link. Serial joints rather than
    one composite joint: Pinocchio's RNEA derivatives are not exact for a
    composite joint's rotational dof (measured: errors of O(100) in dtau/dq).
    The two intermediate bodies are massless.
    """
    base = pin.Model()
    base.name = "planar_base"
    j_x = base.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "base_x")
    base.appendBodyToJoint(j_x, pin.Inertia.Zero(), pin.SE3.Identity())
    base.addBodyFrame("base_x_link", j_x, pin.SE3.Identity(), 0)
    j_z = base.addJoint(j_x, pin.JointModelPZ(), pin.SE3.Identity(), "base_z")
    base.appendBodyToJoint(j_z, pin.Inertia.Zero(), pin.SE3.Identity())
    fz = base.addBodyFrame("base_z_link", j_z, pin.SE3.Identity(), 0)
    tree = pin.buildModelFromXML(urdf_text, pin.JointModelRY())
    model = pin.appendModel(base, tree, fz, pin.SE3.Identity())
    model.name = tree.name
    return model


def load_amber3(total_mass: float | None = amber3.PAPER_MASS) -> RobotModel:
    """AMBER 3 on a planar floating base.

    Parameters
    ----------
    total_mass : float or None, default 33.4
        Scale every link mass and inertia uniformly to this total (the paper
        reports 33.4 kg; the parameter file sums to 28.181 kg). ``None`` keeps
        the file's masses.
    """
    r = RobotModel.from_urdf(
        amber3.amber3_urdf(),
        contact_frames=amber3.CONTACT_FRAMES,
        actuated_joints=amber3.ACTUATED_JOINTS,
        leg_swap=[("l_hip", "r_hip"), ("l_knee", "r_knee"), ("l_ankle", "r_ankle")],
        contact_swap=[("l_heel", "r_heel"), ("l_toe", "r_toe")],
        total_mass=total_mass,
        name="amber3",
    )
    r.spec = dict(loader="amber3", total_mass=total_mass)
    return r


ROBOT_FILE_FIELDS = ("urdf", "contact_frames", "actuated_joints", "leg_swap", "contact_swap")


def load_robot_file(path, total_mass: float | None = None) -> RobotModel:
    """A robot described by a JSON file: ``urdf`` (a path, relative to the JSON
    file, or the XML text), ``contact_frames``, ``actuated_joints``,
    ``leg_swap`` and ``contact_swap`` (lists of name pairs), optionally
    ``total_mass`` (kg), ``torque_limit`` (N m) and ``name``: the arguments of
    :meth:`RobotModel.from_urdf`. ``total_mass`` given here wins over the
    file's. Errors name ``robot`` and the field."""
    import json
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"robot: no such file {str(path)!r}")
    try:
        d = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"robot: {str(path)!r} is not a JSON robot description ({e})") from None
    if not isinstance(d, dict):
        raise ValueError(f"robot: {str(path)!r} must hold a JSON object")
    missing = [k for k in ROBOT_FILE_FIELDS if k not in d]
    unknown = sorted(set(d) - set(ROBOT_FILE_FIELDS) - {"total_mass", "torque_limit", "name"})
    if missing or unknown:
        raise ValueError(f"robot: {str(path)!r} " + (f"lacks {', '.join(missing)}" if missing else "")
                         + ("; " if missing and unknown else "") + (f"has unknown fields {unknown}" if unknown else ""))
    urdf = str(d["urdf"])
    if not urdf.lstrip().startswith("<"):
        up = Path(urdf) if Path(urdf).is_absolute() else path.parent / urdf
        if not up.is_file():
            raise ValueError(f"robot: urdf {urdf!r} not found (relative paths are from {str(path.parent)!r})")
        urdf = str(up)
    kw = {k: d[k] for k in ("torque_limit", "name") if k in d}
    mass = total_mass if total_mass is not None else d.get("total_mass")
    return RobotModel.from_urdf(urdf, d["contact_frames"], d["actuated_joints"],
                                [tuple(p) for p in d["leg_swap"]], [tuple(p) for p in d["contact_swap"]],
                                total_mass=mass, **kw)


def robot_from_spec(spec: dict | None, total_mass: float | None = None) -> RobotModel:
    """The RobotModel a result recorded (``RobotModel.spec``). ``spec`` None
    (files written before results recorded their robot): AMBER 3 at ``total_mass``."""
    if not spec:
        return load_amber3(total_mass)
    spec = dict(spec)
    loader = spec.pop("loader", None)
    if loader == "amber3":
        return load_amber3(spec.get("total_mass"))
    if loader == "urdf":
        return RobotModel.from_urdf(spec.pop("urdf"), **spec)
    raise ValueError(f"robot: unknown loader {loader!r} in the recorded robot spec")
