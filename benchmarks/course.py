"""A course walked in MuJoCo by switching between library gaits, with the steps between them.

    python benchmarks/course.py --library benchmarks/results/library/course/library.npz --speed 0.65 \\
        --course flat:3 ramp:0.1:4 flat:3 stairs:-0.1:4 flat:3 --out benchmarks/results/course \\
        [--transitions solve switch blend] [--gif docs/course.gif [--gif-fps 12]]

For each section (TERRAIN:STEPS) the library's entry of that terrain nearest the speed; the
course laid out of their steps (:func:`amber_opt.sim.course.plan_course`). Per transition
kind asked (``solve``: each step between two sections solved as its own NLP and verified;
``switch``: the next gait from that step on; ``blend``: a joint-space blend of the two), the
course is walked once in MuJoCo (the default controller, nothing tuned) and the script prints
whether it completed, and per section the steps reached and the simulated COT against the
plan's (each gait's COT of the motion) and against the same gait walked alone (as many steps,
from its own start). Solved transitions are kept in ``OUT/transitions/`` and reused when their
two gaits and settings are the same. Results: ``OUT/course.json``.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header  # noqa: E402


def parse_section(text):
    from amber_opt.terrain import parse_terrain
    ter, sep, n = text.rpartition(":")
    if not sep:
        raise SystemExit(f"--course: expected TERRAIN:STEPS, e.g. ramp:0.1:4, got {text!r}")
    try:
        steps = int(n)
    except ValueError:
        raise SystemExit(f"--course: the steps after the last ':' must be an integer, got {text!r}") from None
    return parse_terrain(ter, "--course"), steps


def cached_transition(out: Path, k: int, a, b):
    """The solved step between ``a`` and ``b`` from ``out``, or solved now and kept there."""
    from amber_opt.result import GaitResult
    from amber_opt.transition import solve_transition, transition_settings
    path = out / "transitions" / f"transition_{k}.npz"
    want = transition_settings(a, b)
    if path.exists():
        g = GaitResult.load(path)
        had = g.stats.get("transition", {}).get("settings")
        if had is not None and json.loads(json.dumps(want)) == had:
            return g, True
    g = solve_transition(a, b)
    path.parent.mkdir(parents=True, exist_ok=True)
    g.save(path)
    return g, False


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--library", required=True)
    p.add_argument("--speed", type=float, required=True)
    p.add_argument("--course", nargs="+", required=True, metavar="TERRAIN:STEPS")
    p.add_argument("--transitions", nargs="+", default=["solve", "switch", "blend"], choices=["solve", "switch", "blend"])
    p.add_argument("--out", required=True)
    p.add_argument("--gif", default=None, help="a GIF of the first transition kind's walk")
    p.add_argument("--gif-fps", type=int, default=12)
    a = p.parse_args(argv)
    print(header(), flush=True)
    from amber_opt.library import GaitLibrary
    from amber_opt.sim import simulate
    from amber_opt.sim.course import plan_course, simulate_course
    lib = GaitLibrary.load(a.library)
    sections = lib.course([parse_section(t) for t in a.course], a.speed)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, g, n in sections:
        print(f"section {name}: {n} steps, COT of the motion {g.cot_motion:.4f}, step {g.step_length:.3f} m "
              f"in {g.step_time:.3f} s", flush=True)
    # each gait alone, as many steps as its section
    alone = {}
    for name, g, n in sections:
        if name not in alone:
            r = simulate(g, steps=max(n for m, _, n in sections if m == name), check=False)
            alone[name] = dict(steps=r.steps_completed, fell=r.fell, cot=r.cot)
            print(f"alone {name}: {r.steps_completed} steps{' FELL ' + r.reason if r.fell else ''}, "
                  f"simulated COT {r.cot:.4f}", flush=True)
    results = dict(speed=a.speed, course=a.course, library=a.library, sections=[
        dict(name=name, steps=n, cot_motion=float(g.cot_motion), alone=alone[name]) for name, g, n in sections],
        runs={})
    for kind in a.transitions:
        t0 = time.time()
        if kind == "solve":
            steps, recs = [], []
            for k in range(1, len(sections)):
                g, reused = cached_transition(out, k, sections[k - 1][1], sections[k][1])
                steps.append(g)
                recs.append(reused)
            plan = plan_course(sections, transition=steps)
            for rec, reused in zip(plan.transitions, recs):
                print(f"transition into section {rec['section']}: {rec['kind']}, {rec['status']}, verified "
                      f"{rec['verified']}, {rec['iterations']} iterations, {rec['solve_time']:.0f} s"
                      f"{' (kept from an earlier run)' if reused else ''}, COT of the motion {rec['cot_motion']:.4f}"
                      + (f", failed {rec['failed']}" if rec["failed"] else ""), flush=True)
        else:
            plan = plan_course(sections, transition=kind)
        res = simulate_course(plan)
        print(f"\n== transition {kind} ({time.time() - t0:.0f} s)\n{res.summary()}\n{res.sim.summary()}", flush=True)
        results["runs"][kind] = dict(
            completed=res.completed, steps=res.sim.steps_completed, fell=res.sim.fell, reason=res.sim.reason,
            cot=res.sim.cot, transitions=plan.transitions,
            sections=[dict(name=s.name, steps=s.steps, reached=s.reached, sim_cot=s.sim_cot, plan_cot=s.plan_cot)
                      for s in res.sections],
            tracking_rms=res.sim.tracking_error)
        if a.gif and kind == a.transitions[0]:
            from amber_opt.plots import animate_states
            fps = a.gif_fps
            t = res.sim.t
            pick = np.searchsorted(t, np.arange(t[0], t[-1], 1.0 / fps))
            animate_states(plan.gaits[0].robot(), res.sim.q[pick], plan.terrain, a.gif, fps=fps,
                           title=f"a course walked in MuJoCo, transitions: {kind}",
                           label=lambda k: f"t = {k / fps:.2f} s")
            print(f"wrote {a.gif}")
    (out / "course.json").write_text(json.dumps(results, indent=1, default=float))
    print(f"wrote {out / 'course.json'}")


if __name__ == "__main__":
    main()
