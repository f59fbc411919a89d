"""Named presets: sets of NLP settings, resolved per terrain, documented here and only here.

``solve_gait(terrain, preset="paper")``, ``sweep(..., preset="paper")`` and the
CLI's ``--preset paper`` take them; settings given explicitly win over the
preset's.

``"paper"``: the paper's Table II timing (Chao & Hur), for comparing COT with
its Table II. Every choice, and where it comes from:

* **Domain durations fixed** from Table II's dt of the terrain, read through
  the relation its step times obey (``benchmarks/steptime_formula.py``,
  formula E): step time = sum_n dt_n (N_n - 1) with N = (20, 20, 20, 4), to
  within 3 ms on all seven rows when dt_1 = dt_2 = 0.0285 s (printed 0.030).
  So D1 = D2 = 19 x 0.0285 = 0.5415 s, D3 = 19 dt_3, D4 = 3 dt_4 with the
  terrain's dt_3, dt_4. The durations, not the dt, are fixed: our dt_n is
  one Hermite-Simpson interval (two node gaps), so ``dt_n = D_n / intervals_n``
  at any node count. ``timing="cap"`` caps them instead (a variant: measured,
  it ends Infeasible_Problem_Detected on flat seeds 0-3 where the fixed
  durations converge on 3 of 4, so "fixed" is the default).
* **min_duration = (0, 0, 0, 0)**: the fixed durations replace our default
  0.05 s minima (the stairs' D3 of 0.076-0.114 s is above them anyway).
* **d_min** = :data:`PAPER_D_MIN` = 1.1 m, fitted once on flat ground: the
  best COT of seeds 0-3 is 0.0947 there against the paper's 0.096 (0.0588 at
  1.0 m, 0.1344 at 1.2 m), then held on every terrain. On the cost of the
  motion it still fits: seeds 0 and 1 move at COT 0.0971 and 0.0975 at 1.1 m
  (``benchmarks/paper_preset.py fit``, benchmarks/README.md).
* **hip_speed_min = None, toe_roll_max = None, pitch_max = None**: the
  paper's NLP has no margin on the hip's speed, no cap on the toe roll and
  its own torso pitch rule (+-|alpha| on a ramp), so our walking margins are
  off (the fixed D2 of 0.54 s would conflict with the toe-roll cap anyway).
* Everything else: our defaults (friction 0.6, torque 71.5 N m, index-1
  contact rows, ...).

Only the seven Table II terrains have a "paper" timing; another terrain is
refused with an error naming it.

``"walk"``: the margins for walking the gait in simulation (the walking
issue), on any terrain, set explicitly so that the preset keeps meaning them
whatever the defaults become. Not the paper's. Every choice:

* **The toe roll lasts at most** :data:`WALK_TOE_ROLL_MAX` = 0.3 s
  (``toe_roll_max``, also the default). The COT-optimal ascents roll on the toe for 0.7-1.2 s, where the robot is an
  inverted pendulum on a point that no joint torque can push, and the hip
  slows to a stop or steps back in the plan itself; in simulation they stall
  there and fall back down the slope.
* **The hip keeps moving forward**: ``hip_speed_min`` = 0.3 m/s (also the
  default), 0.5 on ramps rising ``ascent_angle`` = 0.05 rad or more
  (``ascent_hip_speed_min``, also the default): a backward push does not
  stall the robot over its heel, and an ascent reaches each strike fast
  enough to carry its weight over the front heel.
* **The torso swings at most +-0.15 rad** (``pitch_max`` =
  :data:`~amber_opt.nlp.settings.PITCH_MAX`, not a default):
  on Ramp(+-0.2) the paper's rule gives +-0.2; more Ramp(0.2) gaits walk
  with it, fewer Ramp(-0.2) runs converge.
* Everything else: our defaults. The walking figures behind these margins
  were measured on the node quadrature of Eq. 10 (git tag v0.13.0-results,
  benchmarks/README.md, "Gaits that walk") and wait to be measured again.
"""
from __future__ import annotations

from .paper import TABLE_II

#: dt_1 = dt_2 behind every Table II step time (formula E, benchmarks/steptime_formula.py)
PAPER_DT12 = 0.0285
#: nodes per domain in the paper's step-time relation (formula E)
PAPER_NODES = (20, 20, 20, 4)
#: minimum COM travel of the paper preset (m): fitted on flat ground to the paper's COT 0.096
PAPER_D_MIN = 1.1
#: "fixed" (durations fixed) or "cap" (durations at most the paper's)
PAPER_TIMING = "fixed"

#: longest toe roll (s) of the "walk" preset (also the default ``toe_roll_max``)
WALK_TOE_ROLL_MAX = 0.3

PRESETS = ("paper", "walk")

#: what each preset changes against the defaults, in one line (the CLI's --help prints these)
PRESET_SUMMARY = {
    "paper": f"Table II's domain durations fixed, min_duration 0, d_min {PAPER_D_MIN:g} m, the walking margins "
             "(hip_speed_min, toe_roll_max, pitch_max) off; the seven Table II terrains only",
    "walk": "torso pitch within +-0.15 rad (pitch_max); the margins it also sets, toe roll <= 0.3 s and "
            "hip speed >= 0.3 m/s, are the defaults",
}


def paper_durations(name: str) -> tuple:
    """Domain durations (s) of the Table II row ``name`` (a key of :data:`amber_opt.paper.TABLE_II`)."""
    dt = TABLE_II[name][2]
    dts = (PAPER_DT12, PAPER_DT12, dt[2], dt[3])
    return tuple(round(d * (k - 1), 6) for d, k in zip(dts, PAPER_NODES))


def table2_name(terrain) -> str | None:
    """The Table II row of ``terrain`` (its key in ``amber_opt.paper.TABLE_II``), or None."""
    from .terrain import parse_terrain
    for name in TABLE_II:
        if repr(parse_terrain(name)) == repr(terrain):
            return name
    return None


def resolve_preset(preset: str | None, terrain, timing: str | None = None, d_min: float | None = None) -> dict:
    """The settings of ``preset`` for ``terrain`` (an empty dict for None).

    ``timing``: "fixed" or "cap" (default :data:`PAPER_TIMING`); ``d_min``:
    override of :data:`PAPER_D_MIN` (for fitting it)."""
    if preset is None:
        return {}
    if preset not in PRESETS:
        raise ValueError(f"preset: expected one of {PRESETS} or None, got {preset!r}")
    if preset == "walk":
        if timing is not None or d_min is not None:
            raise ValueError(f"preset: 'walk' takes no timing or d_min (those are the 'paper' preset's), "
                             f"got timing={timing!r}, d_min={d_min!r}")
        from .nlp.settings import HIP_SPEED_MIN, PITCH_MAX
        return {"toe_roll_max": WALK_TOE_ROLL_MAX, "hip_speed_min": HIP_SPEED_MIN, "pitch_max": PITCH_MAX}
    name = table2_name(terrain)
    if name is None:
        raise ValueError(f"preset: 'paper' has Table II timing for the paper's seven terrains only, "
                         f"not {terrain!r}")
    timing = PAPER_TIMING if timing is None else timing
    if timing not in ("fixed", "cap"):
        raise ValueError(f"timing: expected 'fixed' or 'cap', got {timing!r}")
    key = "fixed_durations" if timing == "fixed" else "max_durations"
    return {key: paper_durations(name), "min_duration": (0.0, 0.0, 0.0, 0.0),
            "d_min": PAPER_D_MIN if d_min is None else float(d_min), "hip_speed_min": None,
            "toe_roll_max": None, "pitch_max": None}


def apply_preset(preset, terrain, settings: dict) -> dict:
    """``settings`` over the preset's for ``terrain`` (explicit settings win)."""
    out = resolve_preset(preset, terrain)
    out.update(settings)
    return out
