"""Closed-loop MuJoCo simulation of the best flat and Ramp(-0.1) gaits of the Table II runs.

    python benchmarks/simulate.py [--steps 20] [--store benchmarks/results/table2] [--gif]

For each gait and controller (OutputController, the default; PDController,
the baseline): steps completed of --steps undisturbed, the largest forward
and backward push survived (10 steps after a push at 1.5 s, impulses tried in
steps of 5 N s up to 40), steps under +-10 % torso mass, COT in simulation vs
the gait's, real-time factor, and the model agreement. Writes
results/simulate.json and, with --gif, results/sim_flat.gif.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, single_thread_env  # noqa: E402

HERE = Path(__file__).resolve().parent


def push_margin(gait, ctrl, sign, steps=10, at=1.5, top=40.0, inc=5.0):
    from amber_opt.sim import simulate
    best = 0.0
    J = inc
    while J <= top + 1e-9:
        s = simulate(gait, steps=steps, controller=ctrl, disturbance=dict(push=(at, sign * J)), check=False)
        if s.fell or s.steps_completed < steps:
            break
        best = J
        J += inc
    return best


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--store", default=str(HERE / "results" / "table2"))
    p.add_argument("--terrains", nargs="*", default=["flat", "ramp_-0.1"])
    p.add_argument("--gif", action="store_true")
    a = p.parse_args(argv)
    single_thread_env()
    import mujoco

    from amber_opt import load_sweep
    from amber_opt.sim import OutputController, PDController, simulate
    print(header() + f", mujoco {mujoco.__version__}")
    out = {}
    for name in a.terrains:
        g = load_sweep(Path(a.store) / name).best()
        print(f"\n{name}: best gait {g!r}")
        for ctrl in (OutputController(), PDController()):
            cname = type(ctrl).__name__
            s = simulate(g, steps=a.steps, controller=ctrl)
            row = dict(steps=s.steps_completed, of=a.steps, fell=s.fell, reason=s.reason, cot_sim=s.cot,
                       cot_gait=g.cot, rtf=s.real_time_factor, agreement=s.agreement.get("max_rel"),
                       tracking=s.tracking_error)
            mass = {}
            for f in (0.9, 1.1):
                sm = simulate(g, steps=10, controller=ctrl, disturbance=dict(mass=f), check=False)
                mass[str(f)] = sm.steps_completed
            row["mass_steps_of_10"] = mass
            if s.steps_completed >= 10:
                row["push_forward_Ns"] = push_margin(g, ctrl, +1)
                row["push_backward_Ns"] = push_margin(g, ctrl, -1)
            out[f"{name}/{cname}"] = row
            print(f"  {cname:<17} steps {s.steps_completed}/{a.steps}{' fell: ' + s.reason if s.fell else ''}; "
                  f"COT sim {s.cot:.3f} vs gait {g.cot:.3f}; {s.real_time_factor:.1f}x real time; "
                  f"mass 0.9/1.1: {mass['0.9']}/{mass['1.1']} of 10; push fwd/back "
                  f"{row.get('push_forward_Ns', '-')}/{row.get('push_backward_Ns', '-')} N s; "
                  f"agreement {s.agreement.get('max_rel', float('nan')):.1e}", flush=True)
            if a.gif and name == "flat" and cname == "OutputController":
                from amber_opt.model import load_amber3
                from amber_opt.plots import animate_states
                r = load_amber3(g.total_mass)
                k = max(1, int(round(1 / 30 / (s.t[1] - s.t[0]))))
                gif = HERE / "results" / "sim_flat.gif"
                animate_states(r, s.q[::k], g.terrain, gif, fps=30,
                               title=f"MuJoCo, {cname}: {s.steps_completed} steps"
                                     f"{', fell: ' + s.reason if s.fell else ''}")
                print(f"  wrote {gif}")
    (HERE / "results" / "simulate.json").write_text(json.dumps(dict(header=header(), runs=out), indent=1,
                                                               default=str))


if __name__ == "__main__":
    main()
