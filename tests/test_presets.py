"""Presets (amber_opt.presets): the paper's Table II timing as settings, and the duration settings."""
import numpy as np
import pytest

from amber_opt import Flat, GaitNLP, Ramp, Stairs
from amber_opt.presets import PAPER_D_MIN, apply_preset, paper_durations, resolve_preset
from amber_opt.study import PAPER

SMALL = (5, 5, 5, 3)


def test_paper_durations_reproduce_table2_step_times():
    """The preset's durations add up to each Table II step time (the relation of
    benchmarks/steptime_formula.py) within 5 ms, on all seven rows."""
    for name, (_, step_time, _) in PAPER.items():
        assert abs(sum(paper_durations(name)) - step_time) < 0.005, name


def test_resolve_per_terrain_and_explicit_settings_win():
    s = resolve_preset("paper", Stairs(0.08, 0.5))
    assert s["fixed_durations"] == paper_durations("stairs:0.08,0.5")
    assert s["min_duration"] == (0.0, 0.0, 0.0, 0.0) and s["d_min"] == PAPER_D_MIN
    assert s["hip_speed_min"] is None  # the paper's NLP: no margin on the hip's speed
    assert resolve_preset(None, Flat()) == {}
    assert resolve_preset("paper", Ramp(-0.2), timing="cap")["max_durations"] == paper_durations("ramp:-0.2")
    assert apply_preset("paper", Flat(), dict(d_min=0.5, mu=0.8))["d_min"] == 0.5
    with pytest.raises(ValueError, match="preset"):
        resolve_preset("papr", Flat())
    with pytest.raises(ValueError, match="Ramp\\(0.05\\)"):
        resolve_preset("paper", Ramp(0.05))


def test_fixed_and_max_durations_are_dt_bounds():
    D = paper_durations("flat")
    nlp = GaitNLP(Flat(), nodes=SMALL, **resolve_preset("paper", Flat()))
    L = nlp.layout
    intervals = np.array([(M - 1) // 2 for M in L.nodes])
    assert np.allclose(nlp.lb[L.dt_idx] * intervals, D) and np.array_equal(nlp.lb[L.dt_idx], nlp.ub[L.dt_idx])
    cap = GaitNLP(Flat(), nodes=SMALL, max_durations=(0.4, None, 0.2, None), toe_roll_max=None)
    assert cap.ub[L.dt_idx[0]] == pytest.approx(0.2) and cap.ub[L.dt_idx[2]] == pytest.approx(0.1)
    assert cap.ub[L.dt_idx[1]] == 0.5 and cap.lb[L.dt_idx[0]] == pytest.approx(0.025)
    with pytest.raises(ValueError, match="fixed_durations"):
        GaitNLP(Flat(), nodes=SMALL, fixed_durations=(0.5, 0.5, 0.2))
    with pytest.raises(ValueError, match="max_durations"):
        GaitNLP(Flat(), nodes=SMALL, max_durations=(0.5, -1, 0.2, None))
    with pytest.raises(ValueError, match="min_duration"):   # a cap below the minimum duration
        GaitNLP(Flat(), nodes=SMALL, max_durations=(0.01, None, None, None))


@pytest.mark.slow
def test_solve_with_the_paper_preset_keeps_its_durations():
    from amber_opt import solve_gait
    g = solve_gait(Flat(), seed=0, nodes=SMALL, preset="paper", ipopt_options=dict(max_iter=60))
    assert np.allclose(g.durations, paper_durations("flat"), rtol=1e-9)
    assert g.settings["d_min"] == PAPER_D_MIN and g.stats["preset"] == "paper"


def test_toe_roll_max_caps_the_single_toe_domains_only():
    """toe_roll_max (default 0.3 s): the dt of D2 (single support on the stance toe, Fig. 2) and of
    no other domain is capped; None lifts it; max_durations and the cap combine by the smaller;
    fixed_durations win; the paper preset turns it off."""
    from amber_opt.hybrid import forefoot_walking
    from amber_opt.nlp.settings import TOE_ROLL_MAX
    from amber_opt.nlp.variables import is_toe_roll
    base = GaitNLP(Flat(), nodes=SMALL, toe_roll_max=None)
    nlp = GaitNLP(Flat(), nodes=SMALL)
    dt = np.array(base.layout.dt_idx)
    intervals = [(k - 1) // 2 for k in SMALL]
    assert TOE_ROLL_MAX == 0.3 and nlp.settings.toe_roll_max == TOE_ROLL_MAX
    assert nlp.ub[dt[1]] == pytest.approx(TOE_ROLL_MAX / intervals[1]) and base.ub[dt[1]] > nlp.ub[dt[1]]
    other = np.ones(base.layout.n, bool); other[dt[1]] = False
    assert np.array_equal(nlp.ub[other], base.ub[other]) and np.array_equal(nlp.lb, base.lb)
    both = GaitNLP(Flat(), nodes=SMALL, max_durations=(None, 0.2, None, None))
    assert both.ub[dt[1]] == pytest.approx(0.2 / intervals[1])
    wide = GaitNLP(Flat(), nodes=SMALL, max_durations=(None, 0.8, None, None))
    assert wide.ub[dt[1]] == pytest.approx(TOE_ROLL_MAX / intervals[1])
    fixed = GaitNLP(Flat(), nodes=SMALL, fixed_durations=(None, 0.5, None, None))
    assert fixed.lb[dt[1]] == fixed.ub[dt[1]] == pytest.approx(0.5 / intervals[1])
    assert [is_toe_roll(d) for d in forefoot_walking().domains] == [False, True, False, False]
    assert resolve_preset("paper", Flat())["toe_roll_max"] is None
    # the paper preset gives the paper's torso pitch rule back (+-|alpha| on a steep ramp)
    assert resolve_preset("paper", Ramp(0.2))["pitch_max"] is None
    assert GaitNLP(Ramp(0.2), nodes=SMALL, **resolve_preset("paper", Ramp(0.2))).settings.pitch_range == (-0.2, 0.2)
    assert GaitNLP(Ramp(0.2), nodes=SMALL, **resolve_preset("walk", Ramp(0.2))).settings.pitch_range == (-0.15, 0.15)
    with pytest.raises(ValueError, match="toe_roll_max"):
        GaitNLP(Flat(), nodes=SMALL, toe_roll_max=0.0)
    with pytest.raises(ValueError, match="toe_roll_max"):
        GaitNLP(Flat(), nodes=SMALL, min_duration=(0.05, 0.1, 0.05, 0.0), toe_roll_max=0.05)


def test_walk_preset_sets_the_walking_margins():
    """preset "walk": on any terrain, the toe-roll cap and the hip-speed margin, set explicitly
    (so they hold whatever the defaults), and explicit settings win."""
    from amber_opt.nlp.settings import HIP_SPEED_MIN, PITCH_MAX
    from amber_opt.presets import WALK_TOE_ROLL_MAX
    s = resolve_preset("walk", Ramp(0.05))   # not a Table II terrain: fine for "walk"
    assert s == {"toe_roll_max": WALK_TOE_ROLL_MAX, "hip_speed_min": HIP_SPEED_MIN, "pitch_max": PITCH_MAX}
    assert apply_preset("walk", Flat(), dict(toe_roll_max=None))["toe_roll_max"] is None
    with pytest.raises(ValueError, match="timing or d_min"):
        resolve_preset("walk", Flat(), timing="cap")
