"""NLP settings: every value the paper leaves open, named and documented."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

TRANSCRIPTIONS = ("endpoint", "literal", "index1")
# between-node clearance samples per node interval when ``midpoint_samples`` is None
# (stairs: terrains with step_height != 0, their planar stand-in included)
MIDPOINT_SAMPLES_PLANAR = 5
MIDPOINT_SAMPLES_STAIRS = 9
#: default lower bound on the hip's forward speed (m/s), a margin for walking the gait
#: (version 0.9.0; None, the paper's NLP, up to 0.8.0)
HIP_SPEED_MIN = 0.3
#: default longest toe roll (s): a domain of single support on one toe point
#: (Fig. 2's D2) lasts at most this (version 0.10.0; None, the paper's NLP, up to 0.9.0)
TOE_ROLL_MAX = 0.3
#: widest torso pitch (rad) of the "walk" preset (``pitch_max``): on Ramp(+-0.2) the paper's
#: +-|alpha| becomes +-0.15, the flat ground's (version 0.11.0; not a default: measured both ways)
PITCH_MAX = 0.15
#: the hip-speed margin on ascents (``ascent_hip_speed_min``, m/s, version 0.12.0) and the slope from
#: which it applies (``ascent_angle``, rad): a ramp rising at least this steeply. 0.15 in 0.12.0
#: (Ramp(0.2) only); 0.05 from 0.13.0, so that Ramp(0.1) has it too
ASCENT_HIP_SPEED_MIN = 0.5
ASCENT_ANGLE = 0.05
#: sub-intervals of the cost's quadrature per node interval (``power_subintervals``)
POWER_SUBINTERVALS = 4
#: band (N m) of Eq. 4 at the between-node quadrature points (``dynamics_between_nodes``)
DYNAMICS_BETWEEN_NODES = 1.5


@dataclass
class Settings:
    """Settings of :class:`~amber_opt.nlp.GaitNLP` (all keyword arguments).

    Attributes
    ----------
    mu : float, default 0.6
        Coulomb friction coefficient (the paper gives none; 0.6 is a common,
        conservative value for rubber soles on floors).
    d_min : float, default 1.0
        Minimum COM travel over one step (m), Eq. 8. Not given by the paper
        (the same authors used 0.5 m in their IROS 2017 gait paper). Chosen
        from the measured curve (benchmarks/README.md, "Minimum COM travel"):
        at 1.0 m the flat seeds converge as often as at 0.5 m and the gaits
        resemble the paper's (D4 near-instantaneous, D1 and D3 of 0.15-0.4 s);
        at 0.5 m D1 and D3 sit at their 0.05 s minimum. The COT this gives is
        quoted in one place, benchmarks/README.md (the study's flat row).
        ``preset="paper"`` uses 1.1 m (:mod:`amber_opt.presets`).
    pitch_range : (float, float) or None, default None
        Torso pitch bounds (rad). None: the paper's value for the terrain
        (``Terrain.default_pitch_range``): +-0.15 on flat ground and stairs,
        +-max(0.15, |alpha|) on a ramp, then narrowed to +-``pitch_max``.
        The resolved value is recorded. An explicit value is used as given.
    pitch_max : float or None, default None
        Widest torso pitch (rad) the terrain's rule may give (with
        ``pitch_range=None``): a margin for walking the gait, not in the
        paper, whose rule swings the torso over +-|alpha| on a ramp. It
        changes only ramps steeper than 0.15 rad. On Ramp(0.2) the
        COT-optimal gaits swing the torso from bound to bound within a step;
        with ``pitch_max=0.15`` (:data:`PITCH_MAX`, the ``walk`` preset) 17
        of 19 gaits walked against 15 of 20, but two of ten Ramp(-0.2) runs
        that converge without it did not converge with it, so it is not a
        default (benchmarks/README.md, "Version 0.11.0"). None: the paper's
        rule.
    min_duration : tuple of float, default (0.05, 0.05, 0.05, 0.0)
        Minimum duration of each domain (s); sets the lower bound of dt_n to
        ``max(dt_bounds[0], min_duration[n] / intervals_n)``. The paper's
        literal bounds are ``min_duration=(0, 0, 0, 0)``, under which gaits
        "toe roll" (D1, D3, D4 collapse to 1e-5 s).
    dt_bounds : (float, float), default (1e-5, 0.5)
        The paper's bounds on every time step dt_n (s).
    fixed_durations : tuple of (float or None) or None, default None
        Fix the duration of domain n (s): ``dt_n = D_n / intervals_n``; a None
        entry leaves that domain free. Overrides ``min_duration`` and
        ``dt_bounds`` for the domains it names (``preset="paper"`` uses it).
    max_durations : tuple of (float or None) or None, default None
        Cap the duration of domain n (s): ``dt_n <= D_n / intervals_n`` (the
        "cap" variant of the paper preset).
    toe_roll_max : float or None, default :data:`TOE_ROLL_MAX` (0.3)
        Longest toe roll (s): every domain whose only active contact point is
        a toe (single support on the stance toe, Fig. 2's D2) lasts at most
        this; with ``max_durations`` the smaller cap holds, and
        ``fixed_durations`` wins over both. The COT-optimal ascents roll on
        the toe for 0.7-1.2 s, an inverted pendulum on a point that no joint
        torque can push; in simulation they stall there and roll back down
        the slope. A margin for walking the gait, not in the paper; the
        default from version 0.10.0 (the ``"walk"`` preset's cap in 0.9.0).
        Measured in benchmarks/README.md, "Gaits that walk". None: no cap
        (the paper's NLP; the ``"paper"`` preset).
    transcription : str, default "index1"
        Which contact rows are imposed (see :mod:`amber_opt.nlp.schedule`):
        ``"endpoint"`` (position and velocity at the ends of every
        Hermite-Simpson interval, rows implied by other rows left free) or
        ``"literal"`` (position and velocity at every node, as Eq. 13 reads) or
        ``"index1"`` (acceleration rows of Eq. 4 at every node of every active
        point, position only at guards, velocity only after a strike, and
        drift bands ``band_position`` / ``band_velocity`` on position and
        velocity at every active node).
    power : str, default "split"
        How |u_i v_i| of Eq. 9 enters: ``"split"``: ``p+ - p- = u_i v_i``
        with ``p+, p- >= 0`` and cost ``p+ + p-`` (the slack split the paper
        uses for friction; LICQ holds where u = v = 0); ``"abs"``: one slack,
        ``s >= u_i v_i`` and ``s >= -u_i v_i`` (both rows share one gradient
        where u = v = 0, so LICQ fails there).
    power_subintervals : int, default 4
        The cost's quadrature of Eq. 9's power: composite Simpson on this many
        (even) sub-intervals of every node interval. 2 is Eq. 10, Simpson's
        rule on the nodes (the paper's); more adds quadrature points between
        the nodes (:class:`~amber_opt.nlp.blocks.power.BetweenNodePower`),
        where the power is that of the motion the collocation describes (u on
        the quadratic through the interval's nodes, v on the cubic through
        (v, a)). Why not 2: with the power sampled at the nodes only, the
        optimum puts u = 0 or v = 0 on every joint at every node and does its
        work between them, so Eq. 10 reports a fraction of what the motion
        costs (benchmarks/README.md, "Gaits that are what they report").
    velocity_defect_max : float or None, default None
        Bound (m/s, rad/s) on the gap between the two velocities of the
        Hermite-Simpson interpolant of every interval (the derivative of the q
        cubic and the v cubic; :class:`~amber_opt.nlp.blocks.collocation.VelocityDefect`).
        0: consistent by construction (the acceleration linear on every
        interval). None: no such rows (Eq. 3 alone).
    dynamics_between_nodes : float or None, default 1.5
        Impose Eq. 4 also at the cost's between-node quadrature points
        (``power_subintervals`` >= 4), on the motion the collocation
        describes (:class:`~amber_opt.nlp.blocks.dynamics.BetweenNodeDynamics`),
        to within this band (N m; N on the base's x, z). Why: at the nodes
        alone, torques, forces and accelerations that zigzag from node to
        node (directions the cost does not see) and fast transients leave
        the motion between the nodes off its dynamics by tens of N m; held at
        five points of every interval, the largest residual anywhere stays
        under ``verify``'s limit (5 % of the torque bound). 0 (an equality)
        over-constrains the quadratic torques and forces: flat seeds reach
        the iteration cap. None: at the nodes only (the paper's NLP).
    smoothing : float, default 0.0
        Weight of the roughness penalty added to the cost
        (:class:`~amber_opt.nlp.cost.Smoothing`): the squared second
        differences of consecutive nodes' ``smoothing_fields``, each over its
        typical size. 0: off (Eq. 11 alone).
    smoothing_fields : tuple of str, default ("u", "lam", "a")
        Which node fields the penalty smooths: torques, contact forces,
        accelerations.
    midpoint_clearance : bool, default True
        Impose Eq. 16 (``Phi >= 0``) also between adjacent nodes, on the cubic
        Hermite of q with v, for points inactive at both nodes.
    midpoint_samples : int or None, default None
        Fractions ``k / (samples + 1)`` of each node interval where that
        clearance is imposed; None: ``MIDPOINT_SAMPLES_STAIRS`` (9) on stairs
        (and their planar stand-in), ``MIDPOINT_SAMPLES_PLANAR`` (5) elsewhere. With 3, 3 of the
        first 19 converged gaits of the flat study failed ``verify``: the
        swing toe skimming the ground dipped 0.2-0.3 mm below it between the
        samples at 1/2 and 3/4; with 5 all 3 verify, and flat seeds 0-19
        converge 19/20, all verified, at about 27 % more time per iteration
        (benchmarks/README.md, speed table). On stairs 5 are too few: a swing
        heel crossing a stair edge dips into the smooth profile's shoulder
        (a few millimetres of blend) between them (study, stairs -0.1: 22 of
        39 converged gaits verified); with 9, 37 of 40
        (results/stairs_mid9_sweep40.txt).
    clearance_margin : float, default 0.0
        Lower bound (m) of the between-node distance rows of a point inactive
        at both nodes of its interval (and of the sole points' between-node
        rows of a swinging foot): ``Phi >= clearance_margin`` at the samples
        instead of ``>= 0``. Why one would want it: a swing toe that rides up
        the smooth stair profile's blend at a riser grazes it at the samples
        and dips below it between them, by up to the blend's curvature times
        the squared sample spacing over 8 (Stairs(0.08), 9 samples: 0.22 and
        0.39 mm, where ``verify`` allows 0.11 mm); a margin above the dip makes
        clearance at the samples imply clearance between them, at no extra
        rows. Measured on Stairs(0.08), sweep guesses 0-5, under 0.7.0's stage
        sampling (5 samples on the planar stand-in, 9 on the stairs;
        results/stairs008_margin_screen.txt): 0.5 mm made convergence collapse
        (2 of 6 against 4 of 6, none verified, COT twice as high), so it is off
        by default.
    band_position : float, default 1e-4
        index1: |Phi| bound at active nodes (m).
    band_velocity : float, default 1e-3
        index1: |gamma| bound at active nodes (m/s).
    band_between_nodes : bool, default False
        index1: also bound the between-node distance of a point active at both
        nodes of a pair from above (``<= band_position``), so the drift band
        holds between nodes, not only at them. Measured (benchmarks/README.md,
        speed table): at (9, 9, 9, 3) it turns most "active-point drift"
        failures of ``verify`` into passes (verified of converged, seeds 0-9:
        flat 4/9 -> 5/9, Ramp(0.2) 2/8 -> 6/7, Stairs(0.08) 1/8 -> 6/7); at the
        paper's nodes on flat ground, where no gait failed that check, it cost
        convergence (seeds 0-19: 17/20 converged, 15 verified, against 20/20,
        all verified), so it is off by default.
    stance_rows_between_nodes : bool, default False
        index1: keep the between-node rows (``>= -band_position``) of a point
        active at both nodes of a pair. False (the default) leaves them
        unbounded, so IPOPT does not see them: a stance point is held by its
        acceleration rows and its bands at the nodes. Measured on flat seeds
        0-19 (benchmarks/README.md, speed table): 560 rows and 14k nonzeros
        fewer, 20/20 converged and verified, median 12.1 s, mean 13.0 s,
        against 19/20, median 16.6 s, mean 21.5 s with the rows.
    slip_band : float or None, default 1e-4
        Tangential no-slip in position (m): an active point's displacement
        along the terrain tangent from its position at its domain's first node,
        ``|t . (p_c(q_k) - p_c(q_first))| <= slip_band``, at every node of the
        domain (:class:`~amber_opt.nlp.blocks.contact.ContactSlip`). None: no
        such rows, a stance point is held by its velocity band and acceleration
        rows only (the default up to version 0.7.2). Why: on stairs -0.1 a
        re-solved run had its stance toe 2.2 mm off tangentially at the
        midpoint node of D2's last interval (0.1 mm at the interval ends), the
        velocity band holding at every node: the Hermite-Simpson midpoint of a
        fast-rotating foot does not keep a point fixed that is fixed at the
        interval's ends (``verify``'s "active-point sliding" failures, 12 of
        the 24 failures of stairs -0.1's 200 runs under 0.7.2). Screened at
        1e-4 on 52 study runs (benchmarks/README.md, study, "Where the stairs'
        sliding comes from"); the default from version 0.8.0.
    refine : int, default 2
        Rounds of between-node refinement after the solve
        (:mod:`amber_opt.nlp.refine`, done by :func:`amber_opt.solve.solve_gait`):
        the between-node rows are evaluated at 31 fractions of every node
        interval; where a point that must clear the terrain is below its bound
        by more than ``band_position + refine_tol`` (a swinging point may graze
        as deep as the contact band), the samples per interval go from s to
        2 s + 1, and where a stance point leaves its band between nodes,
        ``band_between_nodes`` is switched on; the NLP so refined is solved
        again from the gait. 0: no check, the gait of the first solve (the
        default up to version 0.7.2). The default from version 0.8.0: the
        converged gaits of the 0.7.2 study that failed ``verify`` between nodes
        (a swing heel 0.16-0.94 mm below the surface, a stance point 0.3 %
        past its band) verify after one or two rounds (benchmarks/README.md).
        Iterations and time are summed over the rounds, the status is the last
        solve's, and ``GaitResult.stats["refine"]`` records every round.
    refine_tol : float, default 1e-5
        How far (m) a dense sample may violate a between-node row before the
        NLP is refined: the 10 um ``verify`` allows for sampling between nodes.
    sole_points : int, default 3
        On terrains that are not planar (stairs): points of each sole, evenly
        between heel and toe, kept above the surface at every node and, with
        ``midpoint_clearance``, between nodes (a stair edge under the arch).
    base_x : (float, float), default (-1.0, 3.0)
    base_z : (float, float), default (0.5, 1.1)
        Hip position bounds (m).
    base_speed : float, default 3.0
        |vx|, |vz| bound of the hip (m/s).
    pitch_rate : float, default 5.0
        |torso pitch rate| bound (rad/s).
    joint_speed : float or None, default None
        |joint speed| bound (rad/s); None takes the model's (10 rad/s).
    accel_max : float, default 200.0
        |a| bound on every coordinate (m/s^2, rad/s^2).
    torque_max : float or None, default None
        |u| bound (N m); None takes the model's (71.5 N m).
    torque_headroom : float, default 0.0
        Share of the torque bound left to feedback: the plan's |u| stays within
        ``(1 - torque_headroom) * torque_max`` (the robot's bound is unchanged in
        simulation). A margin for walking the gait, not in the paper.
    touchdown_speed : float or None, default None
        Bound on the normal speed of a striking point just before its impact
        (m/s): gamma_n >= -touchdown_speed at its guard node. None: only the
        paper's gamma_n <= 0 (and ``gamma_max``). A margin for walking the gait.
    hip_speed_min : float or None, default :data:`HIP_SPEED_MIN` (0.3)
        Lower bound on the hip's forward speed vx at every node (m/s): the hip
        never stops or steps back, so its progress is a valid phase for a
        controller that follows it, and a push backwards (5 N s takes 0.18 m/s
        from AMBER 3) does not stall it over its heel. None: only
        ``base_speed`` (the paper's NLP; the default up to version 0.8.0).
        A margin for walking the gait, not in the paper; the default from
        version 0.9.0. Measured on flat seeds 0-19 (benchmarks/README.md,
        "Gaits that walk"): 19 of 20 gaits walk 20 steps and survive pushes of
        +-5 N s and torso mass +-10 % with the default controller, against 15
        of 19 without it (12 of 19 with 0.8.0's kp 150), at a median COT of
        0.081 against 0.064. 0.3 m/s is about a third of the flat gaits' mean
        speed; 0.4 did no better.
    ascent_hip_speed_min : float or None, default :data:`ASCENT_HIP_SPEED_MIN` (0.5)
        On a ramp rising at least ``ascent_angle``, ``hip_speed_min`` is
        raised to this (m/s); it has no effect where ``hip_speed_min`` is None
        (the paper's NLP) or elsewhere. A margin for walking the gait, version
        0.12.0: the cheapest ascent gaits fell because the robot reached the
        strike too slowly to carry its weight over the front heel
        (``fall_cause``: heel only, stall). Measured on runs 0-19 of Ramp(0.2):
        17 of 20 walk 20 steps and the best verified gait walks (COT 0.1850),
        against 15 of 20 and a falling best (0.1844) at 0.3; on runs 0-9 of
        Ramp(0.1): 10 of 10 converge and walk, best COT 0.1095, against 9
        converged, 5 walking, best 0.1161 at 0.3 (benchmarks/README.md,
        "Version 0.12.0" and "Version 0.13.0").
    ascent_angle : float, default :data:`ASCENT_ANGLE` (0.05)
        The slope (rad) from which a ramp counts as an ascent for
        ``ascent_hip_speed_min``. Of the paper's terrains, Ramp(0.1) and
        Ramp(0.2) (0.15 in version 0.12.0: Ramp(0.2) only). Flat ground,
        descents and stairs (whose treads are level) keep ``hip_speed_min``:
        on flat ground a stronger margin (0.4) was measured less robust.
        ``ascent_angle=0`` gives every level or rising terrain the margin
        (flat ground and stairs included).
    swing_clearance : float, default 0.0
        Least terrain distance (m) of the swinging foot's points in the middle
        third (by nodes) of its swing, the nodes at which that foot has no
        active point (Eq. 16's Phi >= 0 becomes Phi >= swing_clearance there).
        A margin for walking the gait (a scuff), not in the paper.
    normal_force_min : float, default 0.0
        Lower bound on the normal force of every active contact point, as a
        share of the body weight (Eq. 13's lambda_n >= 0 becomes lambda_n >=
        normal_force_min m g): on a flat foot, heel and toe both carry load, so
        the centre of pressure stays inside the foot and the ankle keeps
        authority over the body. A margin for walking the gait, not in the paper.
    cost_impacts : bool, default False
        Add the kinetic energy the strikes dissipate to Eq. 9's energy in the
        cost (not the paper's Eq. 11: a hypothesis about its Table II numbers,
        measured in benchmarks/README.md). ``GaitResult.cot`` stays Eq. 11's;
        ``cot_variants["with_impact_losses"]`` is the optimized quantity.
    force_max : float, default 3.0
        Normal contact force bound, in body weights.
    impulse_max : float, default 50.0
        Impact impulse bound (N s), each component.
    gamma_max : float, default 10.0
        Bound on the contact-velocity slacks gamma where they are free (m/s),
        with ``unbounded_velocity="bounded"``.
    unbounded_velocity : str, default "bounded"
        What IPOPT sees of a contact velocity row whose gamma the paper leaves
        unbounded (Eq. 14: both components of an inactive point; Eq. 15: the
        tangential one at a guard). Such a row ``gamma - J v = 0`` only
        defines gamma and constrains nothing else. ``"drop"``: the row is
        given no bound (so it is not passed to IPOPT) and gamma is fixed at
        0: the same rows and variables in every domain, 302 rows and 302
        variables fewer in IPOPT's KKT system at paper nodes. ``"bounded"``:
        gamma in ``[-gamma_max, gamma_max]`` with the row imposed (it also caps
        inactive point speeds at ``gamma_max``). "drop" measured no clear gain
        and one converged gait fewer on flat seeds 0-19 (benchmarks/README.md,
        speed table), so "bounded" stays the default.
    travel_max : float, default 3.0
        Upper bound of the COM travel variable d (m).
    anchor : str, default "l_toe"
        Contact point whose x is 0 at the first node (the paper puts the origin
        at the trailing toe); removes the translation invariance.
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
    cost_impacts: bool = False
    force_max: float = 3.0
    impulse_max: float = 50.0
    gamma_max: float = 10.0
    unbounded_velocity: str = "bounded"
    travel_max: float = 3.0
    anchor: str = "l_toe"
    power: str = "split"
    power_subintervals: int = POWER_SUBINTERVALS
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
        def pos(name):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not v > 0:
                raise ValueError(f"{name}: must be a positive number, got {v!r}")
        for n in ("mu", "d_min", "base_speed", "pitch_rate", "accel_max", "force_max",
                  "impulse_max", "gamma_max", "travel_max", "band_position", "band_velocity"):
            pos(n)
        if self.transcription not in TRANSCRIPTIONS:
            raise ValueError(f"transcription: expected one of {TRANSCRIPTIONS}, got {self.transcription!r}")
        if self.unbounded_velocity not in ("drop", "bounded"):
            raise ValueError(f"unbounded_velocity: expected 'drop' or 'bounded', got {self.unbounded_velocity!r}")
        v = self.power_subintervals
        if isinstance(v, bool) or not isinstance(v, int) or v < 2 or v % 2 or v > 32:
            raise ValueError(f"power_subintervals: expected an even number in 2..32, got {v!r}")
        v = self.velocity_defect_max
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                              or v < 0):
            raise ValueError(f"velocity_defect_max: expected a speed >= 0 (m/s, rad/s) or None, got {v!r}")
        v = self.dynamics_between_nodes
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                              or v < 0):
            raise ValueError(f"dynamics_between_nodes: expected a band >= 0 (N m) or None, got {v!r}")
        if v is not None and self.power_subintervals < 4:
            raise ValueError("dynamics_between_nodes: needs between-node points, power_subintervals >= 4 "
                             f"(got {self.power_subintervals}); the paper's NLP at the nodes only is "
                             "power_subintervals=2 with dynamics_between_nodes=None")
        v = self.smoothing
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise ValueError(f"smoothing: expected a weight >= 0, got {v!r}")
        try:
            fields = tuple(self.smoothing_fields)
        except TypeError:
            fields = None
        if not fields or any(f not in ("u", "lam", "a") for f in fields) or len(set(fields)) != len(fields):
            raise ValueError(f"smoothing_fields: expected some of 'u', 'lam', 'a', got {self.smoothing_fields!r}")
        self.smoothing_fields = fields
        if self.power not in ("split", "abs"):
            raise ValueError(f"power: expected 'split' or 'abs', got {self.power!r}")
        lo, hi = self.dt_bounds
        if not (0 < lo < hi):
            raise ValueError(f"dt_bounds: expected 0 < lo < hi, got {self.dt_bounds!r}")
        if self.pitch_range is not None:
            try:
                lo, hi = (float(v) for v in self.pitch_range)
            except (TypeError, ValueError):
                raise ValueError(f"pitch_range: expected (lo, hi) in rad or None, got {self.pitch_range!r}") from None
            if not lo < hi:
                raise ValueError(f"pitch_range: expected lo < hi, got {self.pitch_range!r}")
        if self.midpoint_samples is not None and (isinstance(self.midpoint_samples, bool)
                                                  or not isinstance(self.midpoint_samples, int)
                                                  or self.midpoint_samples < 1):
            raise ValueError(f"midpoint_samples: expected an integer >= 1 or None, got {self.midpoint_samples!r}")
        v = self.clearance_margin
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v < 0.05:
            raise ValueError(f"clearance_margin: expected a distance in [0, 0.05) m, got {v!r}")
        v = self.slip_band
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v < 0.01):
            raise ValueError(f"slip_band: expected a distance in (0, 0.01) m or None, got {v!r}")
        if isinstance(self.refine, bool) or not isinstance(self.refine, int) or not 0 <= self.refine <= 5:
            raise ValueError(f"refine: expected a number of rounds in 0..5, got {self.refine!r}")
        v = self.refine_tol
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v < 0.01:
            raise ValueError(f"refine_tol: expected a distance in (0, 0.01) m, got {v!r}")
        if isinstance(self.sole_points, bool) or not isinstance(self.sole_points, int) or self.sole_points < 0:
            raise ValueError(f"sole_points: expected an integer >= 0, got {self.sole_points!r}")
        for name in ("midpoint_clearance", "band_between_nodes", "stance_rows_between_nodes", "cost_impacts"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name}: expected True or False, got {getattr(self, name)!r}")
        for name in ("fixed_durations", "max_durations"):
            val = getattr(self, name)
            if val is None:
                continue
            try:
                ok = all(d is None or (not isinstance(d, bool) and float(d) > 0) for d in val)
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ValueError(f"{name}: expected a duration > 0 (s) or None per domain, got {val!r}")
        for name, what in (("pitch_max", "an angle > 0 (rad)"), ("toe_roll_max", "a duration > 0 (s)")):
            v = getattr(self, name)  # a margin: a finite positive bound, or None (off)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                                  or not v > 0):
                raise ValueError(f"{name}: expected {what} or None, got {v!r}")
        h = self.torque_headroom
        if isinstance(h, bool) or not isinstance(h, (int, float)) or not 0.0 <= h < 1.0:
            raise ValueError(f"torque_headroom: expected a share in [0, 1), got {h!r}")
        v = self.touchdown_speed
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0):
            raise ValueError(f"touchdown_speed: expected a speed > 0 (m/s) or None, got {v!r}")
        v = self.swing_clearance
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v < 0.3:
            raise ValueError(f"swing_clearance: expected a height in [0, 0.3) m, got {v!r}")
        v = self.normal_force_min
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v < 0.5:
            raise ValueError(f"normal_force_min: expected a share of the body weight in [0, 0.5), got {v!r}")
        v = self.hip_speed_min
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                              or not -self.base_speed < v < self.base_speed):
            raise ValueError(f"hip_speed_min: expected a speed in (-base_speed, base_speed) = "
                             f"({-self.base_speed:g}, {self.base_speed:g}) m/s or None, got {v!r}")
        v = self.ascent_hip_speed_min
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                              or not 0.0 < v < self.base_speed):
            raise ValueError(f"ascent_hip_speed_min: expected a speed in (0, base_speed) = "
                             f"(0, {self.base_speed:g}) m/s or None, got {v!r}")
        v = self.ascent_angle
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v < math.pi / 2:
            raise ValueError(f"ascent_angle: expected a slope in [0, pi/2) rad, got {v!r}")
        if self.d_min >= self.travel_max:
            raise ValueError(f"d_min: must be below travel_max={self.travel_max}, got {self.d_min!r}")

    def for_terrain(self, terrain) -> "Settings":
        """These settings with every terrain-dependent rule resolved, in one place (a copy):

        * ``pitch_range`` None: the paper's rule for the terrain
          (``Terrain.default_pitch_range``), narrowed to ``+-pitch_max``;
        * ``hip_speed_min`` raised to ``ascent_hip_speed_min`` on a ramp rising
          ``ascent_angle`` or more;
        * ``midpoint_samples`` None: :meth:`samples_between_nodes`.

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
        return out

    def samples_between_nodes(self, terrain) -> int:
        """Between-node clearance samples per interval on ``terrain``:
        ``midpoint_samples``, or by default 9 on a staircase (a terrain that
        rises by steps, ``step_height != 0``: its planar stand-in included)
        and 5 elsewhere (see ``midpoint_samples``). The stand-in counts as a
        staircase because the stage that solves it must sample like the stage
        it prepares: with 5 samples on the stand-in and 9 on the stairs,
        stairs -0.1 converged 15 and verified 4 of its first 20 study guesses
        (COT up to 0.23), against 20 and 20 with 9 in both
        (benchmarks/README.md, study)."""
        if self.midpoint_samples is not None:
            return self.midpoint_samples
        return MIDPOINT_SAMPLES_STAIRS if terrain.step_height != 0 else MIDPOINT_SAMPLES_PLANAR

    def as_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(self).items()}
