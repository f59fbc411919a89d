"""NLP settings: every value the paper leaves open, named and documented."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..validation import check_bool, check_choice, check_number

TRANSCRIPTIONS = ("endpoint", "literal", "index1")
#: between-node clearance samples per node interval when ``midpoint_samples`` is None
#: (stairs: terrains with step_height != 0, their planar stand-in included)
MIDPOINT_SAMPLES_PLANAR = 5
MIDPOINT_SAMPLES_STAIRS = 9
#: least forward speed of the hip (m/s), a walking margin (``hip_speed_min``)
HIP_SPEED_MIN = 0.3
#: longest toe roll (s), a walking margin (``toe_roll_max``)
TOE_ROLL_MAX = 0.3
#: widest torso pitch (rad) of the "walk" preset (``pitch_max``)
PITCH_MAX = 0.15
#: the hip-speed margin on ascents (``ascent_hip_speed_min``, m/s) and the slope from which it
#: applies (``ascent_angle``, rad)
ASCENT_HIP_SPEED_MIN = 0.5
ASCENT_ANGLE = 0.05
#: sub-intervals of the cost's quadrature per node interval (``power_subintervals``), and on
#: stairs: a descent's small energy lets the quadrature's error reach 10 % of it at 4
POWER_SUBINTERVALS = 4
POWER_SUBINTERVALS_STAIRS = 8
#: band (N m) of Eq. 4 at the between-node quadrature points (``dynamics_between_nodes``)
DYNAMICS_BETWEEN_NODES = 1.5
#: a passive prosthetic ankle (``passive``, :func:`prosthesis`): stiffness (N m/rad), damping
#: (N m s/rad) and rest angle (rad). 400 N m/rad is about 5.4 N m/rad per kg of the 74.7 kg
#: human model, within the range reported for the human ankle's quasi-stiffness in stance and
#: for energy-storing prosthetic feet (a few N m/rad/kg); the damping is light.
PROSTHESIS_STIFFNESS = 400.0
PROSTHESIS_DAMPING = 2.0
PROSTHESIS_REST = 0.0


def prosthesis(joint: str = "r_ankle", stiffness: float = PROSTHESIS_STIFFNESS, damping: float = PROSTHESIS_DAMPING,
               rest: float = PROSTHESIS_REST) -> dict:
    """The ``passive`` setting of one passive joint: ``{joint: [stiffness, damping, rest]}``,
    its torque ``u = -stiffness (q - rest) - damping v``, its actuator out of the cost."""
    return {joint: [float(stiffness), float(damping), float(rest)]}


def passive_joints(robot, passive) -> list:
    """``[(actuator index, stiffness, damping, rest), ...]`` of the ``passive`` setting on ``robot``.
    Errors name ``passive`` and the joint."""
    if not passive:
        return []
    names = robot._actuated_names()
    out = []
    for name, law in dict(passive).items():
        if name not in names:
            raise ValueError(f"passive: {name!r} is not an actuated joint of {robot.name} ({', '.join(names)})")
        k, c, rest = (float(v) for v in law)
        out.append((names.index(name), k, c, rest))
    return out


def costed_actuators(robot, passive) -> np.ndarray:
    """Indices (into u) of the actuators the COT counts: all but the ``passive`` joints."""
    skip = {i for i, *_ in passive_joints(robot, passive)}
    return np.array([i for i in range(robot.nu) if i not in skip], dtype=int)


@dataclass
class Settings:
    """Settings of :class:`~amber_opt.nlp.GaitNLP` (all keyword arguments): every value the
    paper leaves open. What each does and why it is what it is: ``docs/settings.md``.

    Attributes
    ----------
    mu : float
        Coulomb friction coefficient.
    d_min, travel_max : float
        Bounds of the COM travel over one step (m, Eq. 8).
    pitch_range : (float, float) or None
        Torso pitch bounds (rad); None: the paper's rule for the terrain, narrowed to ``pitch_max``.
    pitch_max : float or None
        Widest torso pitch the terrain's rule may give (rad); a walking margin.
    min_duration : tuple of float
        Least duration of each domain (s); sets dt_n >= max(dt_bounds[0], min_duration[n] / intervals_n).
    dt_bounds : (float, float)
        The paper's bounds on every time step dt_n (s).
    fixed_durations, max_durations : tuple of (float or None) or None
        Fix or cap the duration of domain n (s); None per domain leaves it free.
    toe_roll_max : float or None
        Longest single support on a toe point (s); a walking margin.
    transcription : {"index1", "literal", "endpoint"}
        Which contact rows are imposed (:mod:`amber_opt.nlp.schedule`).
    base_x, base_z : (float, float)
        Hip position bounds (m).
    base_speed, pitch_rate, joint_speed : float (joint_speed None: the model's)
        Speed bounds (m/s, rad/s).
    accel_max : float
        |a| bound on every coordinate (m/s^2, rad/s^2).
    torque_max : float or None
        |u| bound (N m); None: the model's.
    torque_headroom : float
        Share of the torque bound left to feedback; a walking margin.
    touchdown_speed : float or None
        Bound on a striking point's normal speed before impact (m/s); a walking margin.
    hip_speed_min : float or None
        Least forward speed of the hip at every node (m/s); a walking margin.
    ascent_hip_speed_min, ascent_angle : float or None, float
        ``hip_speed_min`` raised to the first on a ramp rising the second (rad) or more.
    normal_force_min : float
        Least normal force of an active point, a share of the weight; a walking margin.
    swing_clearance : float
        Least terrain distance of the swinging foot mid-swing (m); a walking margin.
    swing_window : (float, float)
        The part of each swing (shares of its nodes, from lift-off) where ``swing_clearance``
        holds; the middle third by default. A foot whose toe skims the ground early in its
        swing (the human model's) needs it wider.
    cost_impacts : bool
        Add the strikes' kinetic-energy loss to the cost (not Eq. 11; ``GaitResult.cot`` stays Eq. 11's).
    force_max, impulse_max, gamma_max : float
        Bounds of the normal force (body weights), impulses (N s), free contact-velocity slacks (m/s).
    unbounded_velocity : {"bounded", "drop"}
        What IPOPT sees of the contact-velocity rows the paper leaves free.
    anchor : str
        Contact point at x = 0 at the first node.
    power : {"split", "abs"}
        How |u_i v_i| of Eq. 9 enters (a slack split, or one slack).
    power_subintervals : int or None
        The cost's quadrature: composite Simpson on this many sub-intervals of every node
        interval, the power between the nodes on the motion; 2 is Eq. 10 on the nodes.
        None: 8 on stairs, 4 elsewhere (:meth:`for_terrain`).
    velocity_defect_max : float or None
        Bound on the gap between the interpolant's two velocities (m/s, rad/s).
    dynamics_between_nodes : float or None
        Eq. 4 within this band (N m) at the cost's between-node points; None: at the nodes only.
    smoothing, smoothing_fields : float, tuple of str
        Weight of a roughness penalty on the second differences of the node fields named.
    midpoint_clearance, midpoint_samples : bool, int or None
        Eq. 16 between adjacent nodes, at this many samples (None: 9 on stairs, 5 elsewhere).
    clearance_margin : float
        Lower bound (m) of the between-node distance rows of points out of contact.
    band_position, band_velocity : float
        index1: drift bands of an active point (m, m/s).
    band_between_nodes, stance_rows_between_nodes : bool
        index1: bound a stance point between nodes from above / keep its between-node rows.
    sole_points : int
        On stairs: points of each sole kept above the surface.
    slip_band : float or None
        An active point's tangential displacement from where its domain began (m).
    refine, refine_tol : int, float
        Rounds of between-node refinement after a solve, and the violation (m) that triggers one.
    restarts_at_cap : int
        Solves again from the last point when IPOPT stops at its iteration cap (the point alone:
        a fresh quasi-Newton model, barrier and multipliers), at most this many times.
    speed, speed_tol : float or None, float
        The step's average speed d / T held within ``speed +- speed_tol`` (m/s; an equality at
        ``speed_tol`` 0); None leaves the speed free (the paper's NLP).
    passive : dict or None
        Joints driven by a spring-damper instead of an actuator (a prosthesis):
        ``{joint: [stiffness N m/rad, damping N m s/rad, rest angle rad]}``, the torque
        ``u = -stiffness (q - rest) - damping v`` at every node, the joint's power out of
        the cost (:func:`prosthesis`). None: every joint actuated.
    boundary, boundary_band : dict or None, float
        A step between two gaits instead of a periodic one (:mod:`amber_opt.transition`):
        ``{"start": q + v, "end": q + v}`` (lists of nq + nv numbers), the state at the first
        node (x excepted: the anchor places it) and at the last, each held within
        ``boundary_band`` (m, rad, m/s, rad/s) of them; Eq. 8's periodic rows are left out (the
        COM travel row stays). None: the periodic step.
    """

    mu: float = 0.6
    d_min: float = 1.0
    pitch_range: tuple | None = None
    pitch_max: float | None = None
    min_duration: tuple = (0.05, 0.05, 0.05, 0.0)
    dt_bounds: tuple = (1e-5, 0.5)
    fixed_durations: tuple | None = None
    max_durations: tuple | None = None
    toe_roll_max: float | None = TOE_ROLL_MAX
    transcription: str = "index1"
    base_x: tuple = (-1.0, 3.0)
    base_z: tuple = (0.5, 1.1)
    base_speed: float = 3.0
    pitch_rate: float = 5.0
    joint_speed: float | None = None
    accel_max: float = 200.0
    torque_max: float | None = None
    torque_headroom: float = 0.0
    touchdown_speed: float | None = None
    hip_speed_min: float | None = HIP_SPEED_MIN
    ascent_hip_speed_min: float | None = ASCENT_HIP_SPEED_MIN
    ascent_angle: float = ASCENT_ANGLE
    normal_force_min: float = 0.0
    swing_clearance: float = 0.0
    swing_window: tuple = (1 / 3, 2 / 3)
    cost_impacts: bool = False
    force_max: float = 3.0
    impulse_max: float = 50.0
    gamma_max: float = 10.0
    unbounded_velocity: str = "bounded"
    travel_max: float = 3.0
    anchor: str = "l_toe"
    power: str = "split"
    power_subintervals: int | None = None
    velocity_defect_max: float | None = None
    dynamics_between_nodes: float | None = DYNAMICS_BETWEEN_NODES
    smoothing: float = 0.0
    smoothing_fields: tuple = ("u", "lam", "a")
    midpoint_clearance: bool = True
    midpoint_samples: int | None = None
    clearance_margin: float = 0.0
    band_position: float = 1e-4
    band_velocity: float = 1e-3
    band_between_nodes: bool = False
    stance_rows_between_nodes: bool = False
    sole_points: int = 3
    slip_band: float | None = 1e-4
    refine: int = 2
    refine_tol: float = 1e-5
    restarts_at_cap: int = 0   # records written before it were solved at 0: SOLVED_BEFORE_ADDED
    speed: float | None = None
    speed_tol: float = 0.0
    boundary: dict | None = None
    boundary_band: float = 1e-3
    passive: dict | None = None

    @classmethod
    def from_kwargs(cls, **kw) -> "Settings":
        names = {f.name for f in dataclasses.fields(cls)}
        for k in kw:
            if k not in names:
                raise ValueError(f"{k}: unknown setting (known: {', '.join(sorted(names))})")
        s = cls(**kw)
        s.validate()
        return s

    def validate(self):
        """Refuse a bad value with one line naming the setting (:mod:`amber_opt.validation`)."""
        num, ch, bo = check_number, check_choice, check_bool
        for n in ("mu", "d_min", "base_speed", "pitch_rate", "accel_max", "force_max", "impulse_max", "gamma_max",
                  "travel_max", "band_position", "band_velocity"):
            num(n, getattr(self, n), lo=0, lo_open=True, what="a positive number")
        ch("transcription", self.transcription, TRANSCRIPTIONS)
        ch("unbounded_velocity", self.unbounded_velocity, ("drop", "bounded"))
        ch("power", self.power, ("split", "abs"))
        num("power_subintervals", self.power_subintervals, lo=2, hi=32, integer=True, allow_none=True)
        if self.power_subintervals is not None and self.power_subintervals % 2:
            raise ValueError(f"power_subintervals: expected an even number in 2..32, got {self.power_subintervals!r}")
        num("velocity_defect_max", self.velocity_defect_max, lo=0, allow_none=True, unit="m/s, rad/s")
        num("dynamics_between_nodes", self.dynamics_between_nodes, lo=0, allow_none=True, unit="N m")
        if (self.dynamics_between_nodes is not None and self.power_subintervals is not None
                and self.power_subintervals < 4):
            raise ValueError("dynamics_between_nodes: needs between-node points, power_subintervals >= 4 "
                             f"(got {self.power_subintervals}); the paper's NLP at the nodes only is "
                             "power_subintervals=2 with dynamics_between_nodes=None")
        num("smoothing", self.smoothing, lo=0, what="a weight")
        try:
            fields = tuple(self.smoothing_fields)
        except TypeError:
            fields = None
        if not fields or any(f not in ("u", "lam", "a") for f in fields) or len(set(fields)) != len(fields):
            raise ValueError(f"smoothing_fields: expected some of 'u', 'lam', 'a', got {self.smoothing_fields!r}")
        self.smoothing_fields = fields
        try:
            lo, hi = (float(v) for v in self.dt_bounds)
        except (TypeError, ValueError):
            lo = hi = float("nan")
        if not (0 < lo < hi):
            raise ValueError(f"dt_bounds: expected (lo, hi) with 0 < lo < hi (s), got {self.dt_bounds!r}")
        if self.pitch_range is not None:
            try:
                lo, hi = (float(v) for v in self.pitch_range)
            except (TypeError, ValueError):
                raise ValueError(f"pitch_range: expected (lo, hi) in rad or None, got {self.pitch_range!r}") from None
            if not lo < hi:
                raise ValueError(f"pitch_range: expected lo < hi, got {self.pitch_range!r}")
        num("midpoint_samples", self.midpoint_samples, lo=1, integer=True, allow_none=True)
        num("clearance_margin", self.clearance_margin, lo=0, hi=0.05, hi_open=True, unit="m", what="a distance")
        num("slip_band", self.slip_band, lo=0, hi=0.01, lo_open=True, hi_open=True, allow_none=True, unit="m",
            what="a distance")
        num("refine", self.refine, lo=0, hi=5, integer=True, what="a number of rounds")
        num("refine_tol", self.refine_tol, lo=0, hi=0.01, lo_open=True, hi_open=True, unit="m", what="a distance")
        num("restarts_at_cap", self.restarts_at_cap, lo=0, hi=5, integer=True, what="a number of solves")
        num("sole_points", self.sole_points, lo=0, integer=True)
        for n in ("midpoint_clearance", "band_between_nodes", "stance_rows_between_nodes", "cost_impacts"):
            bo(n, getattr(self, n))
        for n in ("fixed_durations", "max_durations"):
            val = getattr(self, n)
            if val is None:
                continue
            try:
                ok = all(d is None or (not isinstance(d, bool) and float(d) > 0) for d in val)
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ValueError(f"{n}: expected a duration > 0 (s) or None per domain, got {val!r}")
        num("pitch_max", self.pitch_max, lo=0, lo_open=True, allow_none=True, unit="rad", what="an angle")
        num("toe_roll_max", self.toe_roll_max, lo=0, lo_open=True, allow_none=True, unit="s", what="a duration")
        num("torque_headroom", self.torque_headroom, lo=0, hi=1, hi_open=True, what="a share")
        num("touchdown_speed", self.touchdown_speed, lo=0, lo_open=True, allow_none=True, unit="m/s", what="a speed")
        num("swing_clearance", self.swing_clearance, lo=0, hi=0.3, hi_open=True, unit="m", what="a height")
        try:
            w0, w1 = (float(v) for v in self.swing_window)
            ok = not isinstance(self.swing_window, str) and 0.0 <= w0 < w1 <= 1.0
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"swing_window: expected (start, end) shares of a swing with 0 <= start < end <= 1, "
                             f"got {self.swing_window!r}")
        num("normal_force_min", self.normal_force_min, lo=0, hi=0.5, hi_open=True, what="a share of the body weight")
        num("hip_speed_min", self.hip_speed_min, lo=-self.base_speed, hi=self.base_speed, lo_open=True, hi_open=True,
            allow_none=True, unit="m/s (within base_speed)", what="a speed")
        num("ascent_hip_speed_min", self.ascent_hip_speed_min, lo=0, hi=self.base_speed, lo_open=True, hi_open=True,
            allow_none=True, unit="m/s (within base_speed)", what="a speed")
        num("ascent_angle", self.ascent_angle, lo=0, hi=math.pi / 2, hi_open=True, unit="rad", what="a slope")
        num("speed", self.speed, lo=0, hi=self.base_speed, lo_open=True, allow_none=True,
            unit="m/s (within base_speed)", what="a speed")
        num("speed_tol", self.speed_tol, lo=0, hi=self.speed, hi_open=self.speed is not None,
            unit="m/s (below speed)", what="a speed band")
        num("boundary_band", self.boundary_band, lo=0, hi=0.1, lo_open=True, unit="m, rad, m/s, rad/s",
            what="a band")
        if self.boundary is not None:
            b = self.boundary
            ok = isinstance(b, dict) and set(b) == {"start", "end"}
            try:
                ok = ok and all(np.all(np.isfinite(np.asarray(b[k], float))) and np.ndim(b[k]) == 1
                                for k in ("start", "end"))
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ValueError("boundary: expected None or {'start': q + v, 'end': q + v} (lists of numbers), got "
                                 f"{str(b)[:80]!r}")
            self.boundary = {k: [float(v) for v in b[k]] for k in ("start", "end")}
        if self.passive is not None:
            ok = isinstance(self.passive, dict) and len(self.passive) > 0
            try:
                ok = ok and all(len(v) == 3 and all(math.isfinite(float(x)) for x in v) for v in self.passive.values())
                ok = ok and all(float(v[0]) >= 0 and float(v[1]) >= 0 for v in self.passive.values())
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ValueError("passive: expected None or {joint: [stiffness >= 0, damping >= 0, rest angle]}, got "
                                 f"{str(self.passive)[:80]!r}")
            self.passive = {str(k): [float(x) for x in v] for k, v in self.passive.items()}
        if self.d_min >= self.travel_max:
            raise ValueError(f"d_min: must be below travel_max={self.travel_max}, got {self.d_min!r}")

    def for_terrain(self, terrain) -> "Settings":
        """These settings with every terrain-dependent rule resolved, in one place (a copy):

        * ``pitch_range`` None: the paper's rule for the terrain
          (``Terrain.default_pitch_range``), narrowed to ``+-pitch_max``;
        * ``hip_speed_min`` raised to ``ascent_hip_speed_min`` on a ramp rising
          ``ascent_angle`` or more;
        * ``midpoint_samples`` None: :meth:`samples_between_nodes`;
        * ``power_subintervals`` None: 8 on a staircase (``step_height != 0``, its planar
          stand-in included), 4 elsewhere.

        What :class:`~amber_opt.nlp.GaitNLP` solves and a sweep store records."""
        out = dataclasses.replace(self)
        if out.pitch_range is None:
            lo, hi = (float(v) for v in terrain.default_pitch_range())
            if out.pitch_max is not None:
                lo, hi = max(lo, -float(out.pitch_max)), min(hi, float(out.pitch_max))
            out.pitch_range = (lo, hi)
        else:
            out.pitch_range = tuple(float(v) for v in out.pitch_range)
        if (out.hip_speed_min is not None and out.ascent_hip_speed_min is not None
                and float(terrain.angle) >= float(out.ascent_angle)):
            out.hip_speed_min = max(float(out.hip_speed_min), float(out.ascent_hip_speed_min))
        out.midpoint_samples = self.samples_between_nodes(terrain)
        if out.power_subintervals is None:
            out.power_subintervals = POWER_SUBINTERVALS_STAIRS if terrain.step_height != 0 else POWER_SUBINTERVALS
        return out

    def samples_between_nodes(self, terrain) -> int:
        """Between-node clearance samples per interval on ``terrain``: ``midpoint_samples``,
        or 9 on a staircase (``step_height != 0``, its planar stand-in included, so that the
        stage that solves the stand-in samples like the stage it prepares) and 5 elsewhere."""
        if self.midpoint_samples is not None:
            return self.midpoint_samples
        return MIDPOINT_SAMPLES_STAIRS if terrain.step_height != 0 else MIDPOINT_SAMPLES_PLANAR

    def as_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(self).items()}


#: the value that a store or gait written before a setting existed was solved at, for the settings
#: whose default is not (or may not stay) that value; every other setting was added at its default.
#: A default may change only with an entry here, so that earlier stores still read as what they are.
SOLVED_BEFORE_ADDED: dict = {"restarts_at_cap": 0}


def fill_added_defaults(recorded: dict, current: dict) -> dict:
    """``recorded`` (settings written out by an earlier version) completed by every setting of
    ``current`` it lacks that ``current`` holds at the value the record was solved at: its
    default, or its ``SOLVED_BEFORE_ADDED`` entry. A setting added since at that value leaves the
    NLP and the solve as they were, so it is no difference (sweep stores, warm starts). In place;
    returns ``recorded``."""
    defaults = Settings().as_dict()
    for k, v in current.items():
        if k not in recorded and k in defaults and v == SOLVED_BEFORE_ADDED.get(k, defaults[k]):
            recorded[k] = v
    return recorded
