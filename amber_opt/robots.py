"""Bipeds beyond AMBER 3: a 3D URDF reduced to the sagittal plane, and the robots of
``example-robot-data``.

The reduction (:func:`sagittal_reduction`) turns a 3D biped into the planar model every
other layer takes (:class:`amber_opt.model.RobotModel`):

1. Every joint but each leg's hip, knee and ankle pitch is locked at the URDF's zero
   configuration (Pinocchio's ``buildReducedModel``); the locked bodies are merged into
   the body they hang from, so arms and trunk become part of the torso.
2. At the zero configuration the kept joints must all turn about the lateral axis; the
   world frame of the planar model is x forward, z up (``forward`` and ``up`` name these
   axes in the URDF's root frame), y to the left. A joint whose axis points to the right
   has its angle negated, so that every planar angle turns about +y like AMBER 3's
   (hip < 0 flexion, knee > 0 flexion, ankle > 0 plantarflexion); its limits follow.
3. Each body keeps its mass, its centre of mass projected on the sagittal plane and its
   moment of inertia about the lateral axis through that centre: the planar dynamics
   depend on nothing else. Lateral offsets (the hip width) drop out.
4. The floating base is put at the hip axis (the mean of the two hips' projections).
5. Each foot gets a heel and a toe contact point from its sole's geometry: the points
   of the foot link's collision geometry (its visual geometry if it has none; boxes,
   spheres, cylinders and STL meshes are read), in the sagittal plane at the zero
   configuration; the sole is the lowest of them, the heel the rearmost x and the toe
   the foremost, both at the sole's height. A description may give the points instead.

The result is a planar URDF text (joints ``l_hip, l_knee, l_ankle, r_hip, r_knee,
r_ankle`` about +y, contact frames ``l_heel, l_toe, r_heel, r_toe``), so a reduced robot
is rebuilt, saved with its gaits and exported exactly like AMBER 3.

Torque, speed and angle limits come from the URDF's ``<limit>`` of each kept joint;
where the URDF gives none (effort or velocity 0), :data:`DEFAULT_TORQUE_LIMIT` and
:data:`DEFAULT_VELOCITY_LIMIT` are used.
"""
from __future__ import annotations

import math
import struct
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

#: torque bound (N m) of a kept joint whose URDF gives no effort
DEFAULT_TORQUE_LIMIT = 100.0
#: speed bound (rad/s) of a kept joint whose URDF gives no velocity
DEFAULT_VELOCITY_LIMIT = 10.0
#: |axis . lateral| a kept joint's axis must reach at the zero configuration
AXIS_TOLERANCE = 1e-6

LEG_ROLES = ("hip", "knee", "ankle")
SIDES = ("l", "r")
AXES = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0), "+z": (0, 0, 1), "-z": (0, 0, -1)}


@dataclass(frozen=True)
class BipedDescription:
    """What the sagittal reduction needs to know about a 3D biped.

    Attributes
    ----------
    name : str
    urdf : str
        Path of the URDF (relative paths: from the example-robot-data ``robots`` folder).
    legs : dict
        ``{"l": (hip, knee, ankle), "r": (...)}``: the URDF joint names kept, per leg.
    feet : dict
        ``{"l": link, "r": link}``: the link whose geometry is the sole.
    forward, up : str
        The URDF root frame's axes pointing forward and up (``"+x"``, ``"-z"``, ...).
    contact_points : dict or None
        ``{"heel": (x, z), "toe": (x, z)}`` in the foot's sagittal frame at the zero
        configuration (m, relative to the ankle axis); None: from the sole's geometry.
    source : str
        Where the model comes from (a citation for the docs and summaries).
    settings : dict or None
        NLP settings the robot is solved with unless the caller sets them
        (:attr:`amber_opt.model.RobotModel.settings`): what was measured to make its gaits walk.
    """

    name: str
    urdf: str
    legs: dict
    feet: dict
    forward: str = "+x"
    up: str = "+z"
    contact_points: dict | None = None
    source: str = ""
    settings: dict | None = None


#: the human model's settings (:attr:`BipedDescription.settings`): its light foot's toe skims the
#: ground at 2-6 mm for the first third of the swing in the COT-optimal gait (the middle third's
#: ``swing_clearance`` does not reach it), and in simulation the toe drags and turns the foot;
#: 2 cm over 5-95 % of the swing: flat seeds 0-3 all converge (2 of 4 without), 3 walk 20 steps
#: with the ankles tracked within 0.02-0.15 rad RMS (0.8-1.0 without), COT of the motion
#: 0.064-0.080 (benchmarks/README.md, "Other bipeds")
HUMAN_SETTINGS = {"swing_clearance": 0.02, "swing_window": (0.05, 0.95)}

#: G1's settings: AMBER 3's 1.0 m step (``d_min``) runs a 0.69 m hip height's ankles at their
#: 35 N m limit and none of its gaits walk; at 0.7 m, seeds 0-3 cost 35-60 % less and the flat and
#: one ramp gait walk 20 steps (benchmarks/README.md, "Other bipeds")
G1_SETTINGS = {"d_min": 0.7}


#: the bipeds of example-robot-data this package knows by name (:func:`load_robot`)
BIPEDS = {
    "human": BipedDescription(
        name="human", urdf="human_description/robots/human.urdf",
        legs={"l": ("left_hip_Z", "left_knee_Z", "left_ankle_Z"),
              "r": ("right_hip_Z", "right_knee_Z", "right_ankle_Z")},
        feet={"l": "left_foot", "r": "right_foot"}, forward="+x", up="+y",
        source="example-robot-data human_description (36-dof ISB human model, 74.7 kg)",
        settings=HUMAN_SETTINGS),
    "talos": BipedDescription(
        name="talos", urdf="talos_data/robots/talos_reduced.urdf",
        legs={"l": ("leg_left_3_joint", "leg_left_4_joint", "leg_left_5_joint"),
              "r": ("leg_right_3_joint", "leg_right_4_joint", "leg_right_5_joint")},
        feet={"l": "leg_left_6_link", "r": "leg_right_6_link"}, forward="+x", up="+z",
        source="example-robot-data talos_data talos_reduced.urdf (PAL Robotics TALOS)"),
    "g1": BipedDescription(
        name="g1", urdf="g1_description/urdf/g1_29dof_rev_1_0.urdf",
        legs={"l": ("left_hip_pitch_joint", "left_knee_joint", "left_ankle_pitch_joint"),
              "r": ("right_hip_pitch_joint", "right_knee_joint", "right_ankle_pitch_joint")},
        feet={"l": "left_ankle_roll_link", "r": "right_ankle_roll_link"}, forward="+x", up="+z",
        source="example-robot-data g1_description g1_29dof_rev_1_0.urdf (Unitree G1)",
        settings=G1_SETTINGS),
}


def robots_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data (it ships data, no module)."""
    from importlib import metadata
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise ValueError("robot: example-robot-data is not installed (pip install example-robot-data)") from None
    for f in dist.files or ():
        parts = Path(str(f)).parts
        if "example-robot-data" in parts and "robots" in parts:
            i = parts.index("robots")
            if i > 0 and parts[i - 1] == "example-robot-data":
                return Path(dist.locate_file(Path(*parts[:i + 1])))
    raise ValueError("robot: example-robot-data is installed but its robots folder was not found")


# ------------------------------------------------------------------ the sole's geometry
def _read_stl(path: Path) -> np.ndarray:
    """Vertices (n, 3) of an STL file, binary or ASCII."""
    data = path.read_bytes()
    if len(data) >= 84:
        n = struct.unpack("<I", data[80:84])[0]
        if 84 + 50 * n == len(data):
            rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]),
                                count=n, offset=84)
            return rec["v"].reshape(-1, 3).astype(float)
    text = data.decode("ascii", errors="replace")
    pts = [list(map(float, line.split()[1:4])) for line in text.splitlines() if line.strip().startswith("vertex")]
    if not pts:
        raise ValueError(f"robot: cannot read the mesh {str(path)!r} (neither binary nor ASCII STL)")
    return np.asarray(pts)


def _origin(el) -> pin.SE3:
    o = el.find("origin") if el is not None else None
    xyz = [0.0, 0.0, 0.0] if o is None else [float(s) for s in o.get("xyz", "0 0 0").split()]
    rpy = [0.0, 0.0, 0.0] if o is None else [float(s) for s in o.get("rpy", "0 0 0").split()]
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz))


def _mesh_path(filename: str, urdf_path: Path) -> Path:
    """Where a mesh URL points: ``package://example-robot-data/...`` in the installed data,
    ``package://PKG/...`` in a folder PKG beside the URDF or above it, a plain path from the URDF."""
    if not filename.startswith("package://"):
        p = Path(filename.replace("file://", ""))
        return p if p.is_absolute() else urdf_path.parent / p
    pkg, _, sub = filename[len("package://"):].partition("/")
    candidates = []
    if pkg == "example-robot-data":
        try:
            candidates.append(robots_dir().parent / sub)
        except ValueError:
            pass
    for base in [urdf_path.parent, *urdf_path.parents]:
        candidates.append(base / pkg / sub)
        if base.name == pkg:
            candidates.append(base / sub)
    return next((c for c in candidates if c.is_file()), candidates[0])


def geometry_points(urdf_path: Path, link: str) -> np.ndarray:
    """Points (n, 3) of ``link``'s collision geometry (visual if none) in the link's frame."""
    tree = ET.parse(urdf_path).getroot()
    el = next((e for e in tree.iter("link") if e.get("name") == link), None)
    if el is None:
        raise ValueError(f"robot: no link named {link!r} in {str(urdf_path)!r}")
    shapes = el.findall("collision") or el.findall("visual")
    pts = []
    for s in shapes:
        M = _origin(s)
        g = s.find("geometry")
        g = list(g)[0] if g is not None and len(g) else None
        if g is None:
            continue
        if g.tag == "box":
            a = np.array([float(v) for v in g.get("size").split()]) / 2
            local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * a
        elif g.tag == "sphere":
            r = float(g.get("radius"))
            local = np.vstack([np.zeros(3), r * np.eye(3), -r * np.eye(3)])
        elif g.tag == "cylinder":  # axis z: two rims sampled
            r, h = float(g.get("radius")), float(g.get("length"))
            th = np.linspace(0, 2 * math.pi, 24, endpoint=False)
            local = np.array([[r * math.cos(t), r * math.sin(t), z] for t in th for z in (-h / 2, h / 2)])
        elif g.tag == "mesh":
            path = _mesh_path(g.get("filename"), urdf_path)
            if not path.is_file():
                raise ValueError(f"robot: the mesh {g.get('filename')!r} of link {link!r} is not at {str(path)!r}")
            scale = np.array([float(v) for v in g.get("scale", "1 1 1").split()])
            local = _read_stl(path) * scale
        else:
            continue
        pts.append(local @ M.rotation.T + M.translation)
    if not pts:
        raise ValueError(f"robot: link {link!r} has no geometry to find the sole from; give contact_points")
    return np.vstack(pts)


# ------------------------------------------------------------------ the reduction
@dataclass
class Reduction:
    """A sagittal reduction: the planar URDF and what it was made from.

    Attributes
    ----------
    urdf : str
        The planar URDF text (:meth:`amber_opt.model.RobotModel.from_urdf` takes it).
    signs : dict
        URDF joint name -> +1 or -1: planar angle = sign * URDF angle.
    joints : dict
        Planar joint name (``l_hip`` ...) -> URDF joint name.
    torque_limit, velocity_limit : dict
        Planar joint name -> bound from the URDF (or the defaults).
    contact_points : dict
        ``{"heel": (x, z), "toe": (x, z)}`` per side, in the foot frame (m).
    file_mass : float
        The URDF's total mass (kg).
    """

    urdf: str
    signs: dict
    joints: dict
    torque_limit: dict
    velocity_limit: dict
    contact_points: dict
    file_mass: float
    description: BipedDescription = field(repr=False, default=None)


def _sagittal_frame(forward: str, up: str) -> np.ndarray:
    """R with R @ v_urdf = v_world (world: x forward, y left, z up)."""
    try:
        f, u = np.array(AXES[forward], float), np.array(AXES[up], float)
    except KeyError:
        raise ValueError(f"robot: forward and up must be one of {sorted(AXES)}, got {forward!r}, {up!r}") from None
    if abs(f @ u) > 0:
        raise ValueError(f"robot: forward {forward!r} and up {up!r} must be perpendicular")
    return np.stack([f, np.cross(u, f), u])


def sagittal_reduction(desc: BipedDescription, root: Path | None = None) -> Reduction:
    """Reduce the 3D biped ``desc`` to the sagittal plane (module docstring)."""
    root = robots_dir() if root is None and not Path(desc.urdf).is_absolute() else root
    path = Path(desc.urdf) if Path(desc.urdf).is_absolute() else Path(root) / desc.urdf
    if not path.is_file():
        raise ValueError(f"robot: no URDF at {str(path)!r}")
    full = pin.buildModelFromUrdf(str(path))
    kept = {}
    for side in SIDES:
        if side not in desc.legs or len(desc.legs[side]) != 3:
            raise ValueError(f"robot: legs[{side!r}] must name three joints (hip, knee, ankle), got "
                             f"{desc.legs.get(side)!r}")
        for role, jn in zip(LEG_ROLES, desc.legs[side]):
            if not full.existJointName(jn):
                raise ValueError(f"robot: no joint named {jn!r} in {str(path)!r}")
            if full.joints[full.getJointId(jn)].nv != 1:
                raise ValueError(f"robot: joint {jn!r} is not a one-dof joint")
            kept[f"{side}_{role}"] = jn
    lock = [j for j in range(1, full.njoints) if full.names[j] not in kept.values()]
    red = pin.buildReducedModel(full, lock, pin.neutral(full))
    data = red.createData()
    q0 = pin.neutral(red)
    pin.forwardKinematics(red, data, q0)
    pin.updateFramePlacements(red, data)
    pin.computeJointJacobians(red, data, q0)
    R0 = _sagittal_frame(desc.forward, desc.up)

    def planar(p):  # URDF-root point -> (x, z) of the sagittal plane
        w = R0 @ np.asarray(p, float)
        return np.array([w[0], w[2]])

    jid = {n: red.getJointId(jn) for n, jn in kept.items()}
    signs, pos = {}, {}
    for n, j in jid.items():
        J = pin.getJointJacobian(red, data, j, pin.ReferenceFrame.WORLD)
        axis = R0 @ J[3:, red.joints[j].idx_v]  # the joint's unit axis in the sagittal frame
        lat = float(axis[1])
        if abs(abs(lat) - 1.0) > AXIS_TOLERANCE:
            raise ValueError(f"robot: joint {kept[n]!r} turns about {np.round(axis, 4).tolist()} in the sagittal "
                             "frame (x forward, y left, z up) at the zero configuration, not about the lateral axis")
        signs[kept[n]] = 1 if lat > 0 else -1
        pos[n] = planar(data.oMi[j].translation)
    hip = 0.5 * (pos["l_hip"] + pos["r_hip"])
    if np.linalg.norm(pos["l_hip"] - pos["r_hip"]) > 1e-3:
        raise ValueError("robot: the two hips do not coincide in the sagittal plane (more than 1 mm apart); "
                         "the planar model needs a symmetric pelvis")

    def body(j, origin):
        """mass, COM (x, z) relative to ``origin``, and I_yy about the COM, in the world frame."""
        Y = red.inertias[j]
        M = data.oMi[j]
        com = planar(M.act(Y.lever))
        Iw = R0 @ M.rotation @ Y.inertia @ M.rotation.T @ R0.T
        return float(Y.mass), com - origin, float(Iw[1, 1])

    # contact points
    cps = {}
    for side in SIDES:
        link = desc.feet.get(side)
        if link is None or not red.existFrame(link):
            raise ValueError(f"robot: feet[{side!r}] must name a link of the URDF, got {link!r}")
        ankle = pos[f"{side}_ankle"]
        if desc.contact_points is not None:
            cps[side] = {k: np.asarray(desc.contact_points[k], float) for k in ("heel", "toe")}
            continue
        fr = data.oMf[red.getFrameId(link)]
        pts = geometry_points(path, link) @ fr.rotation.T + fr.translation
        P = np.array([planar(p) for p in pts]) - ankle
        z = float(P[:, 1].min())
        cps[side] = {"heel": np.array([P[:, 0].min(), z]), "toe": np.array([P[:, 0].max(), z])}
    tl, vl, limits = {}, {}, {}
    for n, j in jid.items():
        iv = red.joints[j].idx_v
        iq = red.joints[j].idx_q
        e, v = float(red.effortLimit[iv]), float(red.velocityLimit[iv])
        tl[n] = e if np.isfinite(e) and e > 0 else DEFAULT_TORQUE_LIMIT
        vl[n] = v if np.isfinite(v) and v > 0 else DEFAULT_VELOCITY_LIMIT
        s = signs[kept[n]]
        lo, hi = sorted((s * float(red.lowerPositionLimit[iq]), s * float(red.upperPositionLimit[iq])))
        limits[n] = (lo, hi)
    # the planar URDF
    out = ['<?xml version="1.0"?>\n',
           f'<!-- {desc.name}: sagittal reduction of {desc.source or path.name} by amber_opt.robots. -->\n',
           f'<robot name="{desc.name}">\n']
    parents = {"hip": "torso", "knee": "thigh", "ankle": "shank"}
    links = {"hip": "thigh", "knee": "shank", "ankle": "foot"}
    m, c, I = body(0, hip)
    out.append(_link("torso", m, c, I))
    for side in SIDES:
        prev = hip
        for role in LEG_ROLES:
            n = f"{side}_{role}"
            p = pos[n]
            m, c, I = body(jid[n], p)
            out.append(_link(f"{side}_{links[role]}", m, c, I))
            parent = "torso" if role == "hip" else f"{side}_{parents[role]}"
            out.append(_revolute(n, parent, f"{side}_{links[role]}", p - prev, limits[n], tl[n], vl[n]))
            prev = p
        for k in ("heel", "toe"):
            out.append(f'  <link name="{side}_{k}"/>\n')
            out.append(f'  <joint name="{side}_{k}_joint" type="fixed">\n    <parent link="{side}_foot"/>\n'
                       f'    <child link="{side}_{k}"/>\n'
                       f'    <origin xyz="{cps[side][k][0]:.9g} 0 {cps[side][k][1]:.9g}" rpy="0 0 0"/>\n  </joint>\n')
    out.append('</robot>\n')
    return Reduction(urdf="".join(out), signs=signs, joints=dict(kept), torque_limit=tl, velocity_limit=vl,
                     contact_points={s: {k: tuple(map(float, v)) for k, v in d.items()} for s, d in cps.items()},
                     file_mass=float(sum(Y.mass for Y in full.inertias)), description=desc)


def _link(name, mass, com, iyy) -> str:
    iyy = max(iyy, 1e-9)
    return (f'  <link name="{name}">\n    <inertial>\n'
            f'      <origin xyz="{com[0]:.12g} 0 {com[1]:.12g}" rpy="0 0 0"/>\n'
            f'      <mass value="{mass:.12g}"/>\n'
            f'      <inertia ixx="{iyy:.12g}" ixy="0" ixz="0" iyy="{iyy:.12g}" iyz="0" izz="{iyy:.12g}"/>\n'
            f'    </inertial>\n  </link>\n')


def _revolute(name, parent, child, xyz, limits, effort, velocity) -> str:
    return (f'  <joint name="{name}" type="revolute">\n'
            f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
            f'    <origin xyz="{xyz[0]:.12g} 0 {xyz[1]:.12g}" rpy="0 0 0"/>\n    <axis xyz="0 1 0"/>\n'
            f'    <limit lower="{limits[0]:.12g}" upper="{limits[1]:.12g}" effort="{effort:.12g}" '
            f'velocity="{velocity:.12g}"/>\n  </joint>\n')


PLANAR_CONTACTS = ("l_heel", "l_toe", "r_heel", "r_toe")
PLANAR_JOINTS = tuple(f"{s}_{r}" for s in SIDES for r in LEG_ROLES)


def reduced_robot(desc: BipedDescription, total_mass: float | None = None, root: Path | None = None):
    """The :class:`~amber_opt.model.RobotModel` of ``desc`` reduced to the sagittal plane."""
    from .model import RobotModel
    red = sagittal_reduction(desc, root)
    return RobotModel.from_urdf(
        red.urdf, contact_frames=PLANAR_CONTACTS, actuated_joints=PLANAR_JOINTS,
        leg_swap=[(f"l_{r}", f"r_{r}") for r in LEG_ROLES], contact_swap=[("l_heel", "r_heel"), ("l_toe", "r_toe")],
        total_mass=total_mass, torque_limit=[red.torque_limit[n] for n in PLANAR_JOINTS], name=desc.name,
        settings=desc.settings)


BIPED_FILE_FIELDS = ("urdf", "legs", "feet")
BIPED_FILE_OPTIONAL = ("name", "forward", "up", "contact_points", "source", "settings")


def biped_file(path) -> BipedDescription | None:
    """The :class:`BipedDescription` in a JSON file that has ``legs`` (a 3D URDF to reduce), or
    None for a planar robot description (:func:`amber_opt.model.load_robot_file`).

    Fields: ``urdf`` (relative to the JSON file), ``legs``, ``feet``, optionally ``name``,
    ``forward``, ``up``, ``contact_points``, ``source``, ``settings`` (:class:`BipedDescription`).
    """
    import json
    path = Path(path)
    try:
        d = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None  # load_robot_file names the problem
    if not isinstance(d, dict) or "legs" not in d:
        return None
    missing = [k for k in BIPED_FILE_FIELDS if k not in d]
    unknown = sorted(set(d) - set(BIPED_FILE_FIELDS) - set(BIPED_FILE_OPTIONAL))
    if missing or unknown:
        raise ValueError(f"robot: {str(path)!r} " + (f"lacks {', '.join(missing)}" if missing else "")
                         + ("; " if missing and unknown else "") + (f"has unknown fields {unknown}" if unknown else ""))
    urdf = Path(d["urdf"])
    urdf = urdf if urdf.is_absolute() else (path.parent / urdf).resolve()
    cp = d.get("contact_points")
    return BipedDescription(
        name=str(d.get("name", path.stem)), urdf=str(urdf),
        legs={k: tuple(v) for k, v in d["legs"].items()}, feet=dict(d["feet"]),
        forward=d.get("forward", "+x"), up=d.get("up", "+z"),
        contact_points=None if cp is None else {k: tuple(v) for k, v in cp.items()}, source=d.get("source", ""),
        settings=_file_settings(d.get("settings"), path))


def _file_settings(val, path) -> dict | None:
    """A biped file's ``settings``: NLP settings by name (the NLP checks their names and values
    when it takes them; this layer does not know the NLP)."""
    if val is None:
        return None
    if not isinstance(val, dict) or not all(isinstance(k, str) for k in val):
        raise ValueError(f"robot: {str(path)!r}: settings: expected an object of NLP settings by name, got {val!r}")
    return dict(val)


def load_robot(name="amber3", total_mass: float | None = None):
    """A robot by name or file.

    ``"amber3"`` (the paper's robot, 33.4 kg unless ``total_mass``), ``"human"``, ``"talos"``,
    ``"g1"`` (:data:`BIPEDS`: example-robot-data's models reduced to the sagittal plane, at the
    file's mass unless ``total_mass``), or the path of a JSON file: a 3D biped to reduce
    (:func:`biped_file`, it has ``legs``) or a planar robot
    (:func:`amber_opt.model.load_robot_file`). Errors name ``robot`` and what was given.
    """
    from .model import load_amber3, load_robot_file
    if isinstance(name, BipedDescription):
        return reduced_robot(name, total_mass)
    key = str(name)
    if key.lower() in ("amber3", "amber"):
        return load_amber3() if total_mass is None else load_amber3(total_mass)
    if key.lower() in BIPEDS:
        return reduced_robot(BIPEDS[key.lower()], total_mass)
    p = Path(key)
    if p.suffix.lower() == ".json" or p.is_file():
        desc = biped_file(p)
        return load_robot_file(p, total_mass=total_mass) if desc is None else reduced_robot(desc, total_mass)
    raise ValueError(f"robot: unknown robot {key!r}; expected amber3, {', '.join(BIPEDS)} or a JSON description file")


__all__ = ["BIPEDS", "BipedDescription", "Reduction", "biped_file", "load_robot", "reduced_robot", "robots_dir",
           "sagittal_reduction", "geometry_points", "DEFAULT_TORQUE_LIMIT", "DEFAULT_VELOCITY_LIMIT"]
