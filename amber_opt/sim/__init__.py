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
* :func:`fall_cause`: why a run fell, the first anomaly before the fall
  (early touchdown, heel only, saturation, stall, rolled back, torso).
* :func:`simulate_course`: a course of sections (flat, a ramp, stairs...) walked in one
  simulation, each with its own gait, the steps between them solved
  (:mod:`amber_opt.sim.course`).

Controllers are callables ``u = controller(t, q, v, ctx)`` (``ctx`` holds the
gait, the reference and the robot), see :class:`PDController` (the baseline:
feedforward plus joint PD, indexed by time) and :class:`OutputController`
(the default: torso world pitch and joints as outputs, computed torque with
the loaded contact points pinned, indexed by the hip's progress along the
step).

Settings (documented defaults): ``timestep`` 0.5 ms; contact ``solref``
(0.004, 1.0) (time constant 4 ms, critically damped) and ``solimp`` (0.95,
0.99, 0.001, 0.5, 2); sphere radius 5 mm; friction: the gait's mu; torque limit
the robot's (``torque_limit=None``; a number overrides it); integrator
``implicitfast``. A fall: torso pitch beyond 0.8 rad, the hip below
``FALL_HIP_FRACTION`` of the robot's standing hip height, or a body other
than a foot within 2 cm of the ground.
"""
from .agreement import check_agreement
from .controllers import OutputController, PDController
from .course import CoursePlan, CourseResult, plan_course, simulate_course
from .diagnose import CAUSES, FallDiagnosis, fall_cause
from .loop import FALL_HIP_FRACTION, SimulationResult, simulate
from .mujoco_model import SIM_DEFAULTS, ModelMismatch, build_mujoco
from .reference import Reference

__all__ = ["SIM_DEFAULTS", "FALL_HIP_FRACTION", "ModelMismatch", "build_mujoco", "check_agreement", "Reference",
           "PDController", "OutputController", "SimulationResult", "simulate", "fall_cause", "FallDiagnosis",
           "CAUSES", "CoursePlan", "CourseResult", "plan_course", "simulate_course"]
