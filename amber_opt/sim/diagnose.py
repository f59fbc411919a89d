"""Why a simulated gait fell: the first thing that went wrong before the fall.

``simulate`` says *that* a gait fell and by which rule (nearly always the hip
dropping below its threshold); :func:`fall_cause` says *why*, from the run's
contact events and state trace, looking at the last ``window`` steps before
the fall. Each candidate below is an *anomaly* with an onset time, and the
earliest one is the cause:

``early touchdown``
    a contact point touched the ground while the reference (at the hip's
    progress, the output controller's phase) neither loads it in the present
    domain nor in the next one: a scuff or an early strike.
``heel only``
    a foot stood on its heel, toe off the ground, for at least ``heel_only``
    s while the reference loads that toe: the foot rocked back.
``saturation``
    a joint spent at least ``saturation`` of a step at its torque limit.
``stall``
    the hip's mean forward speed over a step fell below ``stall`` of the
    plan's.
``rolled back``
    the hip moved backward (down the slope on a ramp) faster than
    ``rollback`` m/s.
``torso``
    the torso pitch left the plan's pitch by more than ``pitch_error`` rad.

The fall rule itself (``SimulationResult.reason``) is the cause when nothing
else shows. A run that did not fall has the cause ``""``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

#: the anomaly kinds, in the order they are documented
CAUSES = ("early touchdown", "heel only", "saturation", "stall", "rolled back", "torso", "fall rule")


@dataclass
class FallDiagnosis:
    """Outcome of :func:`fall_cause`.

    Attributes
    ----------
    cause : str
        The earliest anomaly's kind (one of :data:`CAUSES`), or "" when the run did not fall.
    detail : str
        What it was, in words (point, joint, times).
    anomalies : list of (time s, kind, detail)
        Every anomaly found in the window, earliest first.
    """

    cause: str
    detail: str
    anomalies: list = field(default_factory=list)

    def __str__(self):
        return f"{self.cause}: {self.detail}" if self.cause else "did not fall"


def _contact_intervals(events, names, t_end):
    """Per contact point, the (start, end) intervals it touched the ground, from the events log
    (every point starts off the ground)."""
    on = {n: None for n in names}
    out = {n: [] for n in names}
    for t, name, kind in events:
        if name not in on:
            continue
        if kind == "touchdown" and on[name] is None:
            on[name] = t
        elif kind == "liftoff" and on[name] is not None:
            out[name].append((on[name], t)); on[name] = None
    for n, t0 in on.items():
        if t0 is not None:
            out[n].append((t0, t_end))
    return out


def _touching(intervals, t):
    return any(a <= t < b for a, b in intervals)


def fall_cause(result, gait, robot=None, window: float = 1.5, heel_only: float = 0.3, saturation: float = 0.3,
               stall: float = 0.5, rollback: float = 0.2, pitch_error: float = 0.3) -> FallDiagnosis:
    """The first anomaly in the last ``window`` steps before ``result``'s fall (see the module).

    Parameters
    ----------
    result : SimulationResult
        A run of ``gait`` (its ``events``, ``t``, ``q``, ``v``, ``u``).
    gait : GaitResult
    robot : Robot, optional
        Default ``gait.robot()``.
    window, heel_only, saturation, stall, rollback, pitch_error : float
        The thresholds of the anomalies (steps, s, share of a step, share of the plan's speed,
        m/s, rad).
    """
    from .reference import Reference
    if not result.fell:
        return FallDiagnosis("", "")
    r = robot if robot is not None else gait.robot()
    ref = Reference(gait, r)
    t, q, v, u = (np.asarray(a, float) for a in (result.t, result.q, result.v, result.u))
    if len(t) < 2:
        return FallDiagnosis("fall rule", result.reason, [(0.0, "fall rule", result.reason)])
    t_end = float(t[-1])
    t_lo = t_end - window * ref.T
    names = list(r.contact_frames)
    intervals = _contact_intervals(result.events, names, t_end)
    found = []

    def ref_point(x):
        """(step, reference point ``ref.at``) at the hip's progress x (the output controller's phase)."""
        prog = x - gait.q[0, 0]
        if ref.dx <= 0:
            return 0, ref.at(0, 0.0)
        step = max(int(prog // ref.dx), 0)
        return step, ref.at(step, ref.tau_of_progress(prog - step * ref.dx))

    @lru_cache(maxsize=None)
    def ref_k(k):
        """(step, domain, planned torso pitch) of the reference at sample k, worked out once."""
        step, at = ref_point(q[k, 0])
        return step, at[4], at[0][2]

    # early touchdown: a strike the reference does not expect
    for te, name, kind in result.events:
        if kind != "touchdown" or te < max(t_lo, 0.05) or te > t_end:
            continue
        c = names.index(name)
        step, at = ref_point(float(np.interp(te, t, q[:, 0])))
        dom = at[4]
        if c not in ref.allowed(step, dom):
            found.append((te, "early touchdown", f"{name} touched the ground at {te:.2f} s in domain "
                                                 f"{dom + 1} of step {step}, which does not load it"))
    # heel only: a foot on its heel with its toe up while the reference loads the toe
    for side in ("l", "r"):
        heel, toe = f"{side}_heel", f"{side}_toe"
        if heel not in names or toe not in names:
            continue
        ct = names.index(toe)
        start = None
        for k in range(len(t)):
            tk = t[k]
            bad = (_touching(intervals[heel], tk) and not _touching(intervals[toe], tk)
                   and ct in ref.active(*ref_k(k)[:2]))
            if bad and start is None:
                start = tk
            if (not bad or k == len(t) - 1) and start is not None:
                if tk - start >= heel_only and tk >= t_lo:
                    found.append((start, "heel only", f"{side} foot on its heel, toe up, {start:.2f}-{tk:.2f} s "
                                                      "while the reference loads the toe"))
                start = None
    # per step windows: saturation, stall
    ulim = np.asarray(r.torque_limit, float)
    k0 = int(np.searchsorted(t, max(t_lo, 0.0)))
    plan_speed = ref.dx / ref.T if ref.T > 0 else 0.0
    edges = np.arange(t[k0], t_end, ref.T)
    for a in edges:
        m = (t >= a) & (t < min(a + ref.T, t_end))
        if m.sum() < 2 or (t[m][-1] - t[m][0]) < 0.5 * ref.T:
            continue
        sat = (np.abs(u[m]) >= ulim * (1 - 1e-6)).mean(0)
        j = int(np.argmax(sat))
        if sat[j] >= saturation:
            found.append((float(a), "saturation", f"{r.joint_names[j]} at its torque limit {100 * sat[j]:.0f} % "
                                                  f"of the step from {a:.2f} s"))
        span = t[m][-1] - t[m][0]
        mean_speed = (q[m][-1, 0] - q[m][0, 0]) / span
        if plan_speed > 0 and mean_speed < stall * plan_speed:
            found.append((float(a), "stall", f"hip at {mean_speed:.2f} m/s over the step from {a:.2f} s "
                                             f"(plan {plan_speed:.2f})"))
    # rolled back, torso
    along = ref.dx / max(np.hypot(ref.dx, ref.dz), 1e-9), ref.dz / max(np.hypot(ref.dx, ref.dz), 1e-9)
    for k in range(k0, len(t)):
        s_along = v[k, 0] * along[0] + v[k, 1] * along[1]
        if s_along < -rollback:
            found.append((float(t[k]), "rolled back", f"hip moving back at {-s_along:.2f} m/s at {t[k]:.2f} s"))
            break
    for k in range(k0, len(t)):
        e = q[k, 2] - ref_k(k)[2]
        if abs(e) > pitch_error:
            found.append((float(t[k]), "torso", f"torso pitch {q[k, 2]:+.2f} rad, {e:+.2f} from the plan, "
                                                f"at {t[k]:.2f} s"))
            break
    found.sort(key=lambda a: a[0])
    if not found:
        return FallDiagnosis("fall rule", result.reason, [(t_end, "fall rule", result.reason)])
    return FallDiagnosis(found[0][1], found[0][2], found)
