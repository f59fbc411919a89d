"""A course walked in one simulation, each section with its own gait and a solved step between.

A course is a list of sections, each a gait and a number of steps: for example flat ground, a
ramp up, flat ground, stairs down, flat ground, each section walked with a gait solved for its
terrain (a :class:`~amber_opt.library.GaitLibrary` supplies them:
:meth:`~amber_opt.library.GaitLibrary.course`). :func:`plan_course` lays the course out from the
steps: step ``s`` is its gait's step with the legs swapped on odd ``s`` (the legs alternate over
the whole course), placed so that its stance toe stands where the previous step's swing toe
landed. The ground under step ``s``, from its stance toe to the next, is its gait's terrain
translated there (:class:`~amber_opt.terrain.Course`). Where the terrain changes, the change
therefore falls at a stance toe: the step onto a ramp starts with its stance foot on the level
ground at the ramp's foot, the step down the first stair starts on the landing.

**The step between two sections** has its trailing foot on the old terrain and lands on the new
one, so it is neither section's gait. By default (``transition="solve"``) it is solved as its own
NLP (:func:`amber_opt.transition.solve_transition`: from the first gait's state to the second's,
on the course's ground) and verified; ``"switch"`` uses the new section's gait from that step on
and leaves the jump in posture and speed to feedback; ``"blend"`` blends the two gaits' steps in
joint space (no solve). What each costs in the simulation: ``benchmarks/README.md``, "A course".

**The phase across a switch.** The controller
(:class:`~amber_opt.sim.controllers.OutputController`) finds its phase from the hip's progress in
the current step; a step ends when the hip has travelled its gait's step from where that gait
puts the hip at the step's start (:meth:`CourseReference.step_at`). A step whose gait starts the
hip further back than the previous step left it is entered part-way; one that starts it further
forward waits on the clock (the controller's ``min_phase_rate``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..terrain import Course
from ..result import GaitResult
from ..transition import blend_step, merge_pieces, step_advance
from .mujoco_model import SIM_DEFAULTS, build_mujoco, import_mujoco
from .reference import Reference

#: ground laid before the first step and after the last (m)
COURSE_MARGIN = 2.0


@dataclass
class CoursePlan:
    """A course laid out step by step: ``gaits`` (one per step: a section's gait, or the step
    into a section), ``toes`` (N + 1, 2) the stance toe of every step and where the last one
    lands (world x, z), ``sections`` as (name, first step, steps, gait), the ``terrain`` (a
    :class:`~amber_opt.terrain.Course`), and ``transitions``: per section after the first, how
    its first step was made (``kind``, and for a solved one its ``status``, ``verified``,
    ``iterations``, ``solve_time``, ``failed`` checks)."""

    gaits: list
    toes: np.ndarray
    sections: list
    terrain: Course
    transitions: list = field(default_factory=list)
    #: the last section's gait, repeated past the course's end
    final: object = None

    @property
    def steps(self) -> int:
        return len(self.gaits)


#: how a course passes from one section's gait to the next (``transition``)
TRANSITIONS = ("solve", "switch", "blend")


def _transition_step(kind, a, b):
    """The first step of a section walked with ``b`` after one walked with ``a``, and its record."""
    if kind == "switch":
        return b, dict(kind="switch")
    if kind == "blend":
        return blend_step(a, b), dict(kind="blend")
    if isinstance(kind, GaitResult):
        g = kind
    else:
        from ..transition import solve_transition
        g = solve_transition(a, b)
    from ..verify import verify
    rep = verify(g)
    rec = dict(kind="solved", status=g.status, verified=bool(rep.ok), iterations=int(g.iterations),
               solve_time=float(g.solve_time), failed=[c.name for c in rep.checks if not c.passed],
               cot_motion=float(g.cot_motion))
    if g.success and rep.ok:
        return g, rec
    return b, dict(rec, kind="switch (the solved step failed)")


def plan_course(sections, transition="solve") -> CoursePlan:
    """Lay a course out of ``sections``: a list of ``(gait, steps)`` or ``(name, gait, steps)``
    (the name defaults to the gait's terrain). Every gait must be of one robot and anchored at
    its stance toe (the NLP's ``anchor``: the stance toe at x = 0, on the surface, at the step's
    first node).

    ``transition``, how the first step of every section after the first is made (the step whose
    trailing foot is still on the old terrain and whose swing lands on the new):
    ``"solve"``, :func:`~amber_opt.transition.solve_transition` between the two sections' gaits,
    used when it converges and verifies (else the switch, recorded in ``transitions``);
    ``"switch"``, the new section's gait; ``"blend"``, :func:`~amber_opt.transition.blend_step`
    (a reference blended in joint space, no solve); or a list with one entry per section
    boundary, each a solved transition step (GaitResult) or one of those words.
    """
    secs = []
    for k, sec in enumerate(sections):
        if not isinstance(sec, (tuple, list)) or len(sec) not in (2, 3):
            raise ValueError(f"sections[{k}]: expected (gait, steps) or (name, gait, steps), got {sec!r}")
        name, gait, n = sec if len(sec) == 3 else (None, *sec)
        if not isinstance(gait, GaitResult):
            raise TypeError(f"sections[{k}]: expected a GaitResult, got {type(gait).__name__}")
        name = repr(gait.terrain) if name is None else name
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"sections[{k}]: steps must be an integer >= 1, got {n!r}")
        if secs and gait.q.shape[1] != secs[0][1].q.shape[1]:
            raise ValueError(f"sections[{k}]: a gait of another robot than the first section's")
        secs.append((str(name), gait, int(n)))
    if not secs:
        raise ValueError("sections: expected at least one (gait, steps)")
    kinds = list(transition) if isinstance(transition, (list, tuple)) else [transition] * (len(secs) - 1)
    if len(kinds) != len(secs) - 1:
        raise ValueError(f"transition: expected one entry per section boundary ({len(secs) - 1}), got {len(kinds)}")
    for k in kinds:
        if not isinstance(k, GaitResult) and k not in TRANSITIONS:
            raise ValueError(f"transition: expected one of {TRANSITIONS} or a solved step (GaitResult), got {k!r}")
    gaits, toes, spans, pieces, records = [], [np.zeros(2)], [], [], []
    for j, (name, gait, n) in enumerate(secs):
        spans.append((name, len(gaits), n, gait))
        dx, dz = step_advance(gait)
        for i in range(n):
            p = toes[-1]
            lo = -COURSE_MARGIN if not gaits else 0.0
            for xa, za, xb, zb in gait.terrain.segments(lo, dx):
                pieces.append((p[0] + xa, p[1] + za, p[0] + xb, p[1] + zb))
            step = gait
            if i == 0 and j > 0:
                if secs[j - 1][1] is gait:  # the same gait goes on: nothing to join
                    rec = dict(kind="same gait")
                else:
                    step, rec = _transition_step(kinds[j - 1], secs[j - 1][1], gait)
                records.append(dict(rec, section=j))
            gaits.append(step)
            toes.append(p + (dx, dz))
    last = secs[-1][1]
    dx, _ = step_advance(last)
    for xa, za, xb, zb in last.terrain.segments(dx, dx + COURSE_MARGIN):  # beyond the last landing
        p = toes[-2]
        pieces.append((p[0] + xa, p[1] + za, p[0] + xb, p[1] + zb))
    return CoursePlan(gaits=gaits, toes=np.array(toes), sections=spans, terrain=Course(tuple(merge_pieces(pieces))),
                      transitions=records, final=last)


class CourseReference:
    """The reference of a course: step ``s`` is ``plan.gaits[s]``'s step (legs swapped on odd
    ``s``) with its stance toe at ``plan.toes[s]``; past the last step, the last gait repeats.
    The interface of :class:`~amber_opt.sim.reference.Reference` the controllers and the loop
    use."""

    def __init__(self, plan: CoursePlan, robot):
        self.plan, self.r = plan, robot
        self._refs, self._normals = {}, {}
        self.refs = [self._refs.setdefault(id(g), Reference(g, robot)) for g in plan.gaits]
        self.g = plan.gaits[0]
        self.final = self._refs.setdefault(id(plan.final), Reference(plan.final, robot)) if plan.final is not None \
            else self.refs[-1]
        self.T = min(r.T for r in self.refs)
        self.dx = min(r.dx for r in self.refs)
        # where each step's hip travel ends: its gait's hip relative to its stance toe, placed,
        # plus the step's length. Across a switch of gaits the next step's start (its own gait's
        # hip) may lie behind this (the reference then starts the step a little in: the hip is
        # further over the stance foot than its gait starts) or ahead of it (the phase waits,
        # on the clock, until the hip gets there)
        self.ends = np.array([float(g.q[0, 0]) + p[0] + r.dx
                              for g, p, r in zip(plan.gaits, plan.toes[:-1], self.refs)])

    def _step(self, step):
        """(reference, stance toe (x, z)) of step ``step``, continuing the last gait past the end."""
        n = self.plan.steps
        if step < n:
            return self.refs[step], self.plan.toes[step]
        r = self.final
        return r, self.plan.toes[-1] + (step - n) * np.array([r.dx, r.dz])

    @property
    def moves(self):
        return self.dx > 0

    @property
    def min_length(self):
        return self.dx

    def hip_start(self, step):
        r, p = self._step(step)
        return float(r.g.q[0, 0]) + float(p[0])

    def step_at(self, x):
        """The first step whose hip travel has not ended at world x."""
        if x < self.ends[-1]:
            return int(np.searchsorted(self.ends, x, side="right"))
        return self.plan.steps + int((x - self.ends[-1]) // self.final.dx)

    def duration(self, step):
        return self._step(step)[0].T

    def tau_of_progress(self, p, step=0):
        return self._step(step)[0].tau_of_progress(p)

    def normal(self, step):
        """The course's normal under the middle of the stance foot (computed once per step)."""
        out = self._normals.get(step)
        if out is None:
            r, p = self._step(step)
            heel = self.r.contact_positions(r.g.q[0])[0, 0]  # the stance heel's x relative to its toe
            out = self._normals[step] = self.plan.terrain.normal(np.array([p[0] + 0.5 * heel]))[0]
        return out

    def at(self, step, tau):
        r, p = self._step(step)
        q, v, a, u, dom = r.local(tau)
        odd = step % 2
        q, v, a, u = r.g.on_step(odd, q, v, a, u)
        q[0] += p[0] - odd * r.dx
        q[1] += p[1] - odd * r.dz
        return q, v, a, u, dom

    def active(self, step, dom):
        return self._step(step)[0].active(step, dom)

    def allowed(self, step, dom):
        nd = len(self._step(step)[0].seq.domains)
        nxt = (step, dom + 1) if dom + 1 < nd else (step + 1, 0)
        return set(self.active(step, dom)) | set(self.active(*nxt))


@dataclass
class SectionResult:
    """One section of a walked course: its steps reached, the simulated COT over them (actuator
    work over m g times the hip's travel) against the plan's (the gait's COT of the motion)."""

    name: str
    steps: int
    reached: int
    sim_cot: float
    plan_cot: float

    @property
    def ratio(self) -> float:
        return self.sim_cot / self.plan_cot if self.plan_cot > 0 else float("nan")


@dataclass
class CourseResult:
    """:func:`simulate_course`'s outcome: the run (a
    :class:`~amber_opt.sim.loop.SimulationResult`), the plan, and the sections."""

    sim: object
    plan: CoursePlan
    sections: list = field(default_factory=list)

    @property
    def completed(self) -> bool:
        """Every planned step walked, no fall."""
        return not self.sim.fell and self.sim.steps_completed >= self.plan.steps

    def summary(self) -> str:
        lines = [f"course of {self.plan.steps} steps: {'completed' if self.completed else 'NOT completed'}; "
                 f"steps completed {self.sim.steps_completed}" + (f", FELL: {self.sim.reason}" if self.sim.fell else "")]
        lines.append(f"{'section':<34} {'steps':>5} {'reached':>7} {'COT sim':>8} {'COT plan':>8} {'ratio':>6}")
        for s in self.sections:
            lines.append(f"{s.name:<34} {s.steps:>5} {s.reached:>7} {s.sim_cot:>8.4f} {s.plan_cot:>8.4f} "
                         f"{s.ratio:>6.2f}")
        return "\n".join(lines)


def simulate_course(sections, transition="solve", controller=None, robot=None, extra_steps: int = 2,
                    max_time: float | None = None, record_every: int = 4, **settings) -> CourseResult:
    """Walk a course in MuJoCo in one simulation (module docstring).

    Parameters
    ----------
    sections : list of (gait, steps) or (name, gait, steps), or a :class:`CoursePlan`
    transition : str or list, default "solve"
        How the steps between sections are made (:func:`plan_course`; unused with a plan).
    controller : callable(t, q, v, ctx) -> u, default OutputController()
    extra_steps : int, default 2
        Steps of the last gait walked after the course's last planned step (the robot must not
        fall right after it).
    **settings
        Simulation settings (``SIM_DEFAULTS``).
    """
    import_mujoco()
    plan = sections if isinstance(sections, CoursePlan) else plan_course(sections, transition=transition)
    if isinstance(extra_steps, bool) or not isinstance(extra_steps, (int, np.integer)) or extra_steps < 0:
        raise ValueError(f"extra_steps: expected an integer >= 0, got {extra_steps!r}")
    bad = set(settings) - set(SIM_DEFAULTS)
    if bad:
        raise ValueError(f"{sorted(bad)[0]}: unknown simulation setting (known: {', '.join(SIM_DEFAULTS)})")
    from .loop import SimulationResult, closed_loop
    st = dict(SIM_DEFAULTS, **settings)
    first = plan.gaits[0]
    robot = robot if robot is not None else first.robot()
    mu = min(float(g.settings.get("mu", 0.6)) for g in plan.gaits)
    ref = CourseReference(plan, robot)
    steps = plan.steps + int(extra_steps)
    span = (float(plan.toes[0, 0]) - COURSE_MARGIN, float(plan.toes[-1, 0]) + COURSE_MARGIN + extra_steps * ref.final.dx)
    M = build_mujoco(robot, plan.terrain, mu, span, **settings)
    T_end = max_time if max_time is not None else 2.0 * sum(ref.duration(s) for s in range(steps + 2))
    q0, v0 = first.q[0].copy(), first.v[0].copy()
    run = closed_loop(M, robot, ref, plan.terrain, q0, v0, steps, controller, T_end, st, record_every=record_every)
    sim = SimulationResult(**run["result"], settings=dict(st, mu=mu, controller=repr(run["controller"])))
    e, hip = run["energy_by_step"], run["hip_by_step"]
    x_end = float(sim.q[-1, 0]) if len(sim.q) else float(q0[0])
    out = []
    for name, s0, n, gait in plan.sections:
        own = [s for s in range(s0, s0 + n) if s in hip]
        if own:
            x_a = hip[own[0]]
            x_b = hip.get(s0 + n, x_end)
            work = sum(e[s] for s in own)
            cot = work / (robot.weight * (x_b - x_a)) if x_b - x_a > 0.05 else float("nan")
        else:
            cot = float("nan")
        reached = sum(1 for s in own if s + 1 in hip)
        out.append(SectionResult(name=name, steps=n, reached=reached, sim_cot=cot,
                                 plan_cot=float(gait.cot_motion)))
    return CourseResult(sim=sim, plan=plan, sections=out)
