"""Closed-loop simulation of gaits in MuJoCo, an engine that took no part in the optimization.

* :func:`build_mujoco`: the same robot as a MuJoCo model, built with
  ``mujoco.MjSpec`` from the Pinocchio model (bodies, placements, masses,
  COMs, inertias), on a planar base (slide x, slide z, hinge pitch in the
  torso body), with a sphere at each heel and toe contact frame (its lowest
  point on the frame when the foot is flat), the gait's terrain (plane,
  inclined plane or stair boxes), the gait's friction and 71.5 N m motors.
  Only the feet collide.
* :func:`check_agreement`: before anything walks, MuJoCo's inverse dynamics
  at every node of the gait (contacts off) against ``B u + sum J^T f`` with
  the gait's forces and MuJoCo's own contact Jacobians. A mismatch (sign,
  frame, parameter) raises :class:`ModelMismatch`.
* :func:`simulate`: repeats the gait with relabelling and advancing x under a
  controller and optional disturbances; returns a :class:`SimulationResult`.

Controllers are callables ``u = controller(t, q, v, ctx)`` (``ctx`` holds the
gait, the reference and the robot), see :class:`PDController` (the baseline:
feedforward plus joint PD, indexed by time) and :class:`OutputController`
(the default: torso world pitch and joints as outputs, computed torque with
the loaded contact points pinned, indexed by the hip's progress along the
step).

Settings (documented defaults): ``timestep`` 0.5 ms; contact ``solref``
(0.004, 1.0) (time constant 4 ms, critically damped) and ``solimp`` (0.95,
0.99, 0.001, 0.5, 2); sphere radius 5 mm; friction: the gait's mu; torque limit
71.5 N m; integrator ``implicitfast``.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

SIM_DEFAULTS = dict(timestep=0.0005, solref=(0.004, 1.0), solimp=(0.95, 0.99, 0.001, 0.5, 2.0), radius=0.005,
                    torque_limit=71.5, integrator="implicitfast")


class ModelMismatch(RuntimeError):
    """MuJoCo's model does not reproduce the gait's dynamics."""


def _mujoco():
    try:
        import mujoco
    except ImportError as e:  # pragma: no cover - optional
        raise ImportError("simulation needs MuJoCo: pip install 'amber_opt[sim]'") from e
    return mujoco


# ----------------------------------------------------------------- the model
def build_mujoco(robot, terrain, mu: float = 0.6, span=(-2.0, 12.0), roughness=None, torso_mass_scale=1.0,
                 **settings):
    """MuJoCo model (``mujoco.MjModel``) of ``robot`` on ``terrain``.

    ``span``: x range of the terrain geometry (m). ``roughness``: optional
    (sigma, length, seed): flat ground as boxes ``length`` long with heights
    N(0, sigma). ``torso_mass_scale``: multiply the torso's mass and inertia.
    """
    mujoco = _mujoco()
    st = dict(SIM_DEFAULTS, **settings)
    m = robot.model
    spec = mujoco.MjSpec()
    spec.modelname = robot.name
    spec.option.timestep = st["timestep"]
    spec.option.integrator = {"euler": mujoco.mjtIntegrator.mjINT_EULER,
                              "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                              "rk4": mujoco.mjtIntegrator.mjINT_RK4}[st["integrator"]]
    world = spec.worldbody
    _terrain_geoms(spec, world, terrain, mu, span, roughness, st)
    bodies = {0: world}
    # the base: one body carrying slide x, slide z, hinge pitch (Pinocchio joints 1-3)
    base_j = 3
    I = m.inertias[base_j]
    torso = world.add_body(name="torso", pos=[0, 0, 0])
    torso.add_joint(name="base_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    torso.add_joint(name="base_z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
    torso.add_joint(name="pitch", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
    _inertial(torso, I, torso_mass_scale)
    torso.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0, 0, 0.5], size=[0.03, 0, 0],
                   contype=0, conaffinity=0, rgba=[0.2, 0.3, 0.5, 1], mass=0)
    bodies[base_j] = torso
    for j in range(base_j + 1, m.njoints):
        parent = bodies[m.parents[j]]
        p = m.jointPlacements[j].translation
        b = parent.add_body(name=m.names[j], pos=[p[0], p[1], p[2]])
        b.add_joint(name=m.names[j], type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
        _inertial(b, m.inertias[j], 1.0)
        bodies[j] = b
    # segment visuals, and heel / toe spheres with sites at the contact frames
    r = st["radius"]
    for i, fid in enumerate(robot.contact_frame_ids):
        f = m.frames[fid]
        b = bodies[f.parentJoint]
        p = f.placement.translation
        b.add_site(name=robot.contact_frames[i], pos=[p[0], p[1], p[2]], size=[0.004, 0, 0])
        b.add_geom(name=robot.contact_frames[i], type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0, 0],
                   pos=[p[0], p[1], p[2] + r], friction=[mu, 0.005, 0.0001], condim=3, mass=0,
                   solref=list(st["solref"]), solimp=list(st["solimp"]), contype=1, conaffinity=0,
                   rgba=[0.8, 0.2, 0.2, 1])
    for j in range(base_j + 1, m.njoints):
        kids = [k for k in range(m.njoints) if m.parents[k] == j]
        b = bodies[j]
        for k in kids:
            p = m.jointPlacements[k].translation
            b.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, p[0], p[1], p[2]], size=[0.02, 0, 0],
                       contype=0, conaffinity=0, mass=0, rgba=[0.3, 0.5, 0.7, 1])
    for name in robot.model.names[base_j + 1:]:
        a = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.gear = [1, 0, 0, 0, 0, 0]
        a.ctrllimited = True
        a.ctrlrange = [-st["torque_limit"], st["torque_limit"]]
    return spec.compile()


def _inertial(body, I, scale):
    body.mass = float(I.mass) * scale
    body.ipos = [float(v) for v in I.lever]
    d = np.diag(I.inertia) * scale
    body.inertia = [float(v) for v in np.maximum(d, 1e-6)]
    body.explicitinertial = True


def _terrain_geoms(spec, world, terrain, mu, span, roughness, st):
    mujoco = _mujoco()
    from .terrain import Flat, Ramp, Stairs
    common = dict(contype=0, conaffinity=1, friction=[mu, 0.005, 0.0001], condim=3,
                  solref=list(st["solref"]), solimp=list(st["solimp"]), rgba=[0.75, 0.7, 0.62, 1])
    x0, x1 = span
    if isinstance(terrain, Stairs) and terrain.h != 0:
        lo = min(terrain.height_range(x0, x1)) - 1.0
        for e in np.r_[terrain.edges(x0 - terrain.w, x1)]:
            top = terrain.h * float(terrain.tread(e + 1e-9))
            world.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, pos=[e + terrain.w / 2, 0, (top + lo) / 2],
                           size=[terrain.w / 2, 0.5, (top - lo) / 2], **common)
    elif isinstance(terrain, Ramp) and terrain.alpha != 0:
        th = -float(terrain.alpha)
        world.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[50, 1, 0.1],
                       quat=[math.cos(th / 2), 0, math.sin(th / 2), 0], **common)
    elif isinstance(terrain, (Flat, Ramp, Stairs)) or terrain.planar:
        if roughness:
            sigma, length, seed = roughness
            rng = np.random.default_rng(seed)
            xs = np.arange(x0, x1, length)
            for x in xs:
                hgt = 0.0 if -0.6 < x < 0.6 else float(rng.normal(0, sigma))  # the first stance is level
                world.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, pos=[x + length / 2, 0, hgt - 0.5],
                               size=[length / 2, 0.5, 0.5], **common)
        else:
            world.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[50, 1, 0.1], **common)
    else:
        raise ValueError(f"terrain: no MuJoCo geometry for {terrain!r}")


# ----------------------------------------------------- the agreement check
def check_agreement(gait, robot=None, mjmodel=None, rtol: float = 1e-6):
    """MuJoCo inverse dynamics at the gait's nodes vs ``B u + sum J^T f``.

    Returns dict(max_abs, max_rel, per_node); raises ModelMismatch above rtol
    (relative to the largest generalized force at that node)."""
    mujoco = _mujoco()
    robot = robot if robot is not None else _robot_of(gait)
    M = mjmodel if mjmodel is not None else build_mujoco(robot, gait.terrain, gait.settings.get("mu", 0.6))
    d = mujoco.MjData(M)
    saved = M.opt.disableflags
    M.opt.disableflags = saved | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    sites = [mujoco.mj_name2id(M, mujoco.mjtObj.mjOBJ_SITE, n) for n in robot.contact_frames]
    per, worst_abs, worst_rel = [], 0.0, 0.0
    try:
        for k in range(len(gait.t)):
            d.qpos[:] = gait.q[k]; d.qvel[:] = gait.v[k]; d.qacc[:] = gait.a[k]
            mujoco.mj_inverse(M, d)
            tau = d.qfrc_inverse.copy()
            rhs = np.zeros(M.nv)
            rhs[robot.actuated] += gait.u[k]
            for c, sid in enumerate(sites):
                f = gait.contact_forces[k, c]
                if not np.any(f):
                    continue
                jacp = np.zeros((3, M.nv))
                mujoco.mj_jacSite(M, d, jacp, None, sid)
                rhs += jacp[0] * f[0] + jacp[2] * f[1]
            err = float(np.abs(tau - rhs).max())
            rel = err / max(1.0, float(np.abs(tau).max()))
            per.append(rel)
            worst_abs, worst_rel = max(worst_abs, err), max(worst_rel, rel)
    finally:
        M.opt.disableflags = saved
    out = dict(max_abs=worst_abs, max_rel=worst_rel, per_node=np.array(per))
    if worst_rel > rtol:
        k = int(np.argmax(per))
        raise ModelMismatch(f"MuJoCo's inverse dynamics differs from the gait's at node {k}: relative error "
                            f"{worst_rel:.2e} > {rtol:g} (max {worst_abs:.3e} N m); a sign, frame or parameter "
                            f"mismatch between the models")
    return out


def _robot_of(gait):
    from .model import load_amber3
    return load_amber3(gait.total_mass)


# ------------------------------------------------------------- the reference
class Reference:
    """The gait repeated: step s uses the gait (relabelled when s is odd),
    advanced by s (dx, dz); within a step, q by cubic Hermite, a linearly."""

    def __init__(self, gait, robot):
        self.g, self.r = gait, robot
        self.T = float(gait.t[-1])
        self.dx = float(gait.q[-1, 0] - gait.q[0, 0])
        self.dz = float(gait.q[-1, 1] - gait.q[0, 1])
        t = np.asarray(gait.t)
        self.t = t
        keep = np.r_[True, np.diff(t) > 0]  # drop the duplicated boundary times for the lookup
        self.keep_idx = np.nonzero(keep)[0]
        # hip progress over the step, for the phase variable (monotone envelope)
        self.hip = np.maximum.accumulate(gait.q[self.keep_idx, 0] - gait.q[0, 0])
        from .hybrid import heel_toe_walking
        self.seq = heel_toe_walking()

    def local(self, tau):
        """q, v, a, u, domain index at time tau in [0, T] of the gait (unrelabelled)."""
        g = self.g
        tau = float(np.clip(tau, 0.0, self.T))
        # the last node at or before tau, then its successor (same domain, h > 0)
        k = int(np.searchsorted(self.t, tau, side="right") - 1)
        k = min(max(k, 0), len(self.t) - 2)
        while k < len(self.t) - 2 and self.t[k + 1] <= self.t[k]:
            k += 1
        h = self.t[k + 1] - self.t[k]
        if h <= 0:
            return g.q[k], g.v[k], g.a[k], g.u[k], int(g.domain[k]) - 1
        s = (tau - self.t[k]) / h
        from .export import hermite_rate
        from .verify import hermite
        q = hermite(g.q[k], g.v[k], g.q[k + 1], g.v[k + 1], h, np.array([s]))[0]
        v = hermite_rate(g.q[k], g.v[k], g.q[k + 1], g.v[k + 1], h, np.array([s]))[0]
        a = (1 - s) * g.a[k] + s * g.a[k + 1]
        u = (1 - s) * g.u[k] + s * g.u[k + 1]
        return q, v, a, u, int(g.domain[k]) - 1

    def at(self, step, tau):
        q, v, a, u, dom = self.local(tau)
        q = q.copy()
        if step % 2 == 1:
            R = self.r.relabel
            q, v, a, u = R.q(q), R.v(v), R.v(a), R.u(u)
        q[0] += step * self.dx
        q[1] += step * self.dz
        return q, v, a, u, dom

    def tau_of_progress(self, p):
        """Time in the step at which the hip has advanced p (m) from its start."""
        return float(np.interp(p, self.hip, self.t[self.keep_idx]))

    def active(self, step, dom):
        """Contact indices active in domain ``dom`` of step ``step`` (relabelled)."""
        names = self.seq.domains[dom].active
        idx = [self.r.contact_frames.index(n) for n in names]
        if step % 2 == 1:
            idx = [int(self.r.relabel.contact_perm[i]) for i in idx]
        return idx


# -------------------------------------------------------------- controllers
@dataclass
class PDController:
    """Baseline: u = u_ff(t) + kp (q_ref - q) + kd (v_ref - v) on the joints, indexed by time."""

    kp: float = 600.0
    kd: float = 30.0

    def __call__(self, t, q, v, ctx):
        ref = ctx["ref"]
        step = int(t // ref.T)
        qr, vr, _, ur, _ = ref.at(step, t - step * ref.T)
        j = ctx["robot"].actuated
        return ur + self.kp * (qr[j] - q[j]) + self.kd * (vr[j] - v[j])


@dataclass
class OutputController:
    """Computed torque on outputs, indexed by the hip's progress along the step.

    Phase: the step index and the time in the step come from the hip's x
    relative to the step's start (so a slow or fast robot stays on the
    reference's path instead of on its clock). ``speed_scaling`` also scales
    the reference velocity by the actual over the reference hip speed
    (clipped to [0.5, 2]); measured on the best flat gait of the Table II
    runs, that feeds speed back (the robot sped up to 1.8 m/s and fell after
    5 steps), so it is off by default (10 of 10 steps).
    Loaded points: those touching the ground in the simulation that are
    active in the reference's domain or the next (``pin_actual``; else the
    reference domain's active points), less any
    whose normal force comes out negative (an active set, re-solved).
    Outputs: the torso's world pitch (weight ``w_pitch``) and every actuated
    joint (weight 1), each tracked as ``a_des = a_ref + kp e + kd de``.
    Per control step it solves, in least squares, ``M a + h = B u + J_c^T f``
    (exact), ``J_c a + Jdot_c v = 0`` for the loaded points (those active in
    the reference's domain, exact), the output accelerations (weighted), and
    ``u`` close to the feedforward (weight ``w_ff``); u is saturated at the
    torque limit. Defaults measured on the best flat, Ramp(-0.1) and
    Ramp(-0.2) gaits of the Table II runs (20 steps each): w_ff 0.1 walks all
    three; 0.03 and 1e-3 walk flat only (the computed forces ask more
    friction than the slope gives), 0.3 falls on the ramps after 5-9 steps.
    """

    kp: float = 150.0
    kd: float = 25.0
    w_pitch: float = 10.0
    w_ff: float = 0.1
    pin_actual: bool = False
    speed_scaling: bool = False

    def __call__(self, t, q, v, ctx):
        import pinocchio as pin
        ref, r = ctx["ref"], ctx["robot"]
        st = ctx.setdefault("ctrl_state", {})
        prog = q[0] - ref.g.q[0, 0]
        if ref.dx > 0:
            step = max(int(prog // ref.dx), st.get("step", 0))  # never step back
        else:
            step = int(t // ref.T)
        st["step"] = step
        tau = ref.tau_of_progress(prog - step * ref.dx) if ref.dx > 0 else t - step * ref.T
        qr, vr, ar, ur, dom = ref.at(step, tau)
        # speed along the path
        kv = 1.0
        if self.speed_scaling and abs(vr[0]) > 1e-3:
            kv = float(np.clip(v[0] / vr[0], 0.5, 2.0))
        vr = vr * kv
        ar = ar * kv * kv
        m, d = r.model, ctx["pin_data"]
        pin.computeAllTerms(m, d, q, v)
        M = np.triu(d.M) + np.triu(d.M, 1).T  # Pinocchio fills the upper triangle
        hvec = d.nle.copy()
        act = r.actuated
        nv, nu = m.nv, len(act)
        pins = list(ref.active(step, dom))
        if self.pin_actual and "contact" in ctx:
            # touching the ground now (MuJoCo) and active in the reference's domain or the next
            # one (a strike that came early); a point due to lift is left free
            nd = len(ref.seq.domains)
            nxt_step, nxt = (step, dom + 1) if dom + 1 < nd else (step + 1, 0)
            allowed = set(pins) | set(ref.active(nxt_step, nxt))
            pins = [c for c in range(r.nc) if ctx["contact"][c] and c in allowed]
        pin.forwardKinematics(m, d, q, v, np.zeros(nv))
        pin.updateFramePlacements(m, d)
        Jall, ball = {}, {}
        for c in pins:
            fid = r.contact_frame_ids[c]
            Jall[c] = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)[[0, 2]]
            ball[c] = -pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED).linear[[0, 2]]
        nvec = ctx.setdefault("normal", ref.g.terrain.frame()[1])
        B = np.zeros((nv, nu)); B[act, np.arange(nu)] = 1.0
        # tasks: rows over [a, u] (forces are free), then the pins' forces
        sel = [2] + list(act)
        wts = [self.w_pitch] + [1.0] * nu
        ydes = np.array([ar[i] + self.kp * (qr[i] - q[i]) + self.kd * (vr[i] - v[i]) for i in sel])
        # active set on the unilateral contacts: drop a pinned point whose normal force is negative
        while True:
            k = 2 * len(pins)
            Jc = np.vstack([Jall[c] for c in pins]) if pins else np.zeros((0, nv))
            bc = np.concatenate([ball[c] for c in pins]) if pins else np.zeros(0)
            n = nv + nu + k
            Aeq = np.zeros((nv + k, n)); beq = np.zeros(nv + k)
            Aeq[:nv, :nv] = M; Aeq[:nv, nv:nv + nu] = -B; Aeq[:nv, nv + nu:] = -Jc.T; beq[:nv] = -hvec
            Aeq[nv:, :nv] = Jc; beq[nv:] = bc
            Aw = np.zeros((len(sel) + nu, n)); bw = np.zeros(len(sel) + nu)
            for row, (i, w) in enumerate(zip(sel, wts)):
                Aw[row, i] = w; bw[row] = w * ydes[row]
            for i in range(nu):
                Aw[len(sel) + i, nv + i] = self.w_ff; bw[len(sel) + i] = self.w_ff * ur[i]
            K = np.block([[Aw.T @ Aw + 1e-9 * np.eye(n), Aeq.T], [Aeq, np.zeros((len(beq), len(beq)))]])
            sol = np.linalg.lstsq(K, np.r_[Aw.T @ bw, beq], rcond=1e-12)[0]
            if not pins:
                break
            f = sol[nv + nu:n].reshape(-1, 2) @ nvec
            worst = int(np.argmin(f))
            if f[worst] >= 0:
                break
            pins.pop(worst)
        return sol[nv:nv + nu]


# --------------------------------------------------------------- simulation
@dataclass
class SimulationResult:
    steps_completed: int
    fell: bool
    reason: str
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    u: np.ndarray
    events: list
    cot: float
    tracking_error: dict
    real_time_factor: float
    agreement: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)

    def summary(self) -> str:
        rms = ", ".join(f"{k} {v:.3f}" for k, v in self.tracking_error.items())
        return (f"steps completed {self.steps_completed}{'  FELL: ' + self.reason if self.fell else ''}\n"
                f"simulated {self.t[-1]:.2f} s at {self.real_time_factor:.1f}x real time; COT in simulation "
                f"{self.cot:.3f}\njoint tracking RMS (rad): {rms}\n"
                f"model agreement: max relative error {self.agreement.get('max_rel', float('nan')):.1e}")


def simulate(gait, steps: int = 10, controller=None, disturbance=None, robot=None, check: bool = True,
             max_time: float | None = None, record_every: int = 4, **settings) -> SimulationResult:
    """Simulate ``steps`` steps of ``gait`` in MuJoCo under ``controller``.

    Parameters
    ----------
    gait : GaitResult
    steps : int, default 10
    controller : callable(t, q, v, ctx) -> u, default OutputController()
    disturbance : dict, optional
        ``push``: (time s, impulse N s) horizontal on the torso over 50 ms
        (> 0 forward); ``mass``: torso mass factor (e.g. 1.1); ``mu``:
        friction coefficient replacing the gait's; ``roughness``: (sigma m,
        length m, seed) random height of flat ground.
    check : bool, default True
        Run :func:`check_agreement` first (raises ModelMismatch).
    **settings
        Simulation settings (``SIM_DEFAULTS``: timestep, solref, solimp, radius, ...).
    """
    mujoco = _mujoco()
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise ValueError(f"steps: expected an integer >= 1, got {steps!r}")
    robot = robot if robot is not None else _robot_of(gait)
    if gait.q.shape[1] != robot.nq or gait.u.shape[1] != robot.nu:
        raise ValueError(f"gait: its q has {gait.q.shape[1]} and u {gait.u.shape[1]} columns, the robot "
                         f"{robot.name!r} has nq={robot.nq}, nu={robot.nu}: a gait of another robot")
    dist = dict(disturbance or {})
    unknown = set(dist) - {"push", "mass", "mu", "roughness"}
    if unknown:
        raise ValueError(f"disturbance: unknown keys {sorted(unknown)} (known: push, mass, mu, roughness)")
    bad = set(settings) - set(SIM_DEFAULTS)
    if bad:
        raise ValueError(f"{sorted(bad)[0]}: unknown simulation setting (known: {', '.join(SIM_DEFAULTS)})")
    st = dict(SIM_DEFAULTS, **settings)
    mu = float(dist.get("mu", gait.settings.get("mu", 0.6)))
    ref = Reference(gait, robot)
    span = (-2.0, 2.0 + (steps + 2) * max(ref.dx, 0.3))
    agreement = {}
    if check:
        agreement = check_agreement(gait, robot, build_mujoco(robot, gait.terrain, mu, span, **settings))
    M = build_mujoco(robot, gait.terrain, mu, span, roughness=dist.get("roughness"),
                     torso_mass_scale=float(dist.get("mass", 1.0)), **settings)
    d = mujoco.MjData(M)
    d.qpos[:] = gait.q[0]; d.qvel[:] = gait.v[0]
    mujoco.mj_forward(M, d)
    controller = controller if controller is not None else OutputController()
    ctx = dict(ref=ref, robot=robot, gait=gait, pin_data=robot.model.createData())
    geoms = [mujoco.mj_name2id(M, mujoco.mjtObj.mjOBJ_GEOM, n) for n in robot.contact_frames]
    gid = {g: i for i, g in enumerate(geoms)}
    torso = mujoco.mj_name2id(M, mujoco.mjtObj.mjOBJ_BODY, "torso")
    ulim = st["torque_limit"]
    T_end = max_time if max_time is not None else (steps + 1.5) * ref.T * 2.0
    dt = M.opt.timestep
    push = dist.get("push")
    in_contact = np.zeros(robot.nc, bool)
    P0 = robot.contact_positions(gait.q[0])
    in_contact_raw = gait.terrain.distance(P0[:, 0], P0[:, 1]) < 1e-4  # before the first step
    last_change = np.full(robot.nc, -1.0)
    events = []
    ts, qs, vs, us = [], [], [], []
    energy = 0.0
    x_start = float(d.qpos[0])
    fell, reason = False, ""
    strikes = 0
    last_strike_x = -np.inf
    pdata = robot.model.createData()
    t0 = time.perf_counter()
    nstep = 0
    err_sq = np.zeros(robot.nu)
    n_err = 0
    while d.time < T_end:
        t = float(d.time)
        q, v = d.qpos.copy(), d.qvel.copy()
        ctx["contact"] = in_contact_raw
        u = np.clip(np.asarray(controller(t, q, v, ctx), float), -ulim, ulim)
        d.ctrl[:] = u
        d.xfrc_applied[torso, :] = 0.0
        if push is not None and push[0] <= t < push[0] + 0.05:
            d.xfrc_applied[torso, 0] = push[1] / 0.05
        mujoco.mj_step(M, d)
        nstep += 1
        energy += float(np.sum(np.abs(u * d.qvel[robot.actuated]))) * dt
        # contact events (a change that holds for 5 ms)
        now = np.zeros(robot.nc, bool)
        for i in range(d.ncon):
            c = d.contact[i]
            for g in (c.geom1, c.geom2):
                if g in gid and c.dist < 1e-4:
                    now[gid[g]] = True
        in_contact_raw = now.copy()
        for c in range(robot.nc):
            if now[c] != in_contact[c]:
                if last_change[c] < 0:
                    last_change[c] = t
                elif t - last_change[c] >= 0.005:
                    in_contact[c] = now[c]
                    last_change[c] = -1.0
                    kind = "touchdown" if now[c] else "liftoff"
                    events.append((round(t - 0.005, 4), robot.contact_frames[c], kind))
                    if kind == "touchdown" and robot.contact_frames[c].endswith("heel"):
                        pos = d.site_xpos[mujoco.mj_name2id(M, mujoco.mjtObj.mjOBJ_SITE, robot.contact_frames[c])]
                        if pos[0] > last_strike_x + 0.25 * max(ref.dx, 0.1) and t > 0.05:
                            strikes += 1
                            last_strike_x = pos[0]
            else:
                last_change[c] = -1.0
        if nstep % record_every == 0:
            ts.append(t); qs.append(q); vs.append(v); us.append(u)
            # tracking error at the recorded samples, against the reference point of the
            # hip's progress (the output controller's phase)
            s_ = ctx.get("ctrl_state", {}).get("step", int(t // ref.T))
            tau = ref.tau_of_progress(q[0] - gait.q[0, 0] - s_ * ref.dx) if ref.dx > 0 else t - s_ * ref.T
            err_sq += (ref.at(s_, tau)[0][robot.actuated] - q[robot.actuated]) ** 2
            n_err += 1
        # falls
        fell, reason = _fallen(robot, pdata, d.qpos, gait.terrain)
        if fell:
            break
        if strikes >= steps and d.time > 0.2:
            # finish until the trailing toe lifts (or 0.3 s), so the last step is whole
            if ctx.setdefault("_done_at", t) + 0.3 < t:
                break
    wall = time.perf_counter() - t0
    dist_x = float(d.qpos[0]) - x_start
    cot = energy / (robot.weight * dist_x) if dist_x > 0.05 else float("nan")
    rms = np.sqrt(err_sq / max(n_err, 1))
    names = [robot.model.names[j] for j in range(4, robot.model.njoints)]
    return SimulationResult(steps_completed=int(min(strikes, steps)), fell=fell, reason=reason, t=np.array(ts),
                            q=np.array(qs), v=np.array(vs), u=np.array(us), events=events, cot=cot,
                            tracking_error=dict(zip(names, rms.tolist())),
                            real_time_factor=float(d.time) / max(wall, 1e-9), agreement=agreement,
                            settings=dict(st, mu=mu, disturbance=dist, controller=repr(controller)))


def _fallen(robot, data, q, terrain):
    import pinocchio as pin
    if abs(q[2]) > 0.8:
        return True, f"torso pitch {q[2]:.2f} rad beyond 0.8"
    ground = float(terrain.height(np.array([q[0]]))[0])
    if q[1] - ground < 0.45:
        return True, f"hip {q[1] - ground:.2f} m above the ground (< 0.45)"
    pin.forwardKinematics(robot.model, data, q)
    for j in range(4, robot.model.njoints):
        p = data.oMi[j].translation
        if j in robot.contact_body:
            continue
        if p[2] - float(terrain.height(np.array([p[0]]))[0]) < 0.02:
            return True, f"{robot.model.names[j]} touched the ground"
    return False, ""
