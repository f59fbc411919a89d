"""The human model with a passive prosthetic ankle against the intact model, on flat ground.

    python benchmarks/prosthesis.py [--seeds 4] [--first-seed 0] [--workers 2] [--joint r_ankle]
        [--stiffness 400] [--damping 2] [--rest 0] [--d-min 1.0] [--speed V] [--walk STEPS]
        [--set KEY=VALUE ...] [--restart-capped DIR] [--cache DIR] [--out DIR]

Per seed, three gaits of ``load_robot("human")`` from the same seeded random guess:

* ``symmetric``: the one-step periodic gait (heel-toe sequence, legs relabelled), d >= d_min;
* ``two_step``: the two-step sequence (no relabelling), all joints actuated, d >= 2 d_min:
  the control, what the longer period alone changes;
* ``prosthesis``: the two-step sequence with ``--joint`` passive (``Settings.passive``: the
  spring-damper law, its power out of the cost).

``--speed V`` holds every gait's average speed at V m/s (``Settings.speed``), so that the
three are compared at one speed; by default the speed is free. Every gait is verified (every check, the passive law's too). Printed and written to
``OUT/prosthesis.json``: status, iterations, COT of the motion, speed, and per step of the
period (the step whose stance leg is the left, then the right) its length (hip travel), its
duration, its single support and its double support; per leg the positive and the absolute
work of its actuated joints over the period (J; a passive joint's work is its spring's, given
apart with each ankle's positive and negative work; the symmetric gait's period is two steps,
its legs alike by construction); asymmetry indices 2 |a - b| / (a + b). ``--walk STEPS``: each
converged gait is also walked STEPS steps in MuJoCo (``walk_test``, the default controller; a
passive joint is a spring-damper there) and its row gets ``walks``, ``sim_steps``, ``sim_reason``,
``sim_cot`` and the RMS tracking error per joint. Gaits are cached in --cache
(default /tmp/amber_opt_prosthesis, with ``_speedV`` for --speed) so a second pass only reports.

``--set KEY=VALUE`` passes NLP settings to every solve (cache and output named after them).
``--restart-capped DIR`` takes the gaits of an earlier pass from DIR (its --cache) and solves
each that stopped at the iteration cap once more from its point alone: the restart
``Settings.restarts_at_cap=1`` makes after the same first solve (``tests/test_solve.py`` asserts
the two agree), without solving the first 1500 iterations again. Iterations and time are summed;
gaits that did not stop at the cap are reported as they are.
"""
from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, parse_kv, single_thread_env  # noqa: E402

HERE = Path(__file__).resolve().parent
KINDS = ("symmetric", "two_step", "prosthesis")
#: IPOPT's wall-time limit (s): a two-step solve is twice the NLP, and two share the cores; the
#: iteration cap (1500) is what stops a run, not the clock
WALL_TIME = 3600.0


def solve_one(kind, seed, law, d_min, cache, speed=None, wall=WALL_TIME, settings=None, restart_from=None):
    single_thread_env()
    from amber_opt import Flat, GaitResult, solve_gait
    from amber_opt.robots import load_robot
    from amber_opt.solve import AT_THE_CAP, restart_entry
    path = Path(cache) / f"{kind}_{seed:03d}.npz"
    if path.exists() and GaitResult.load(path).status != "Maximum_WallTime_Exceeded":
        return kind, seed, str(path)  # (a run stopped by the clock is solved again)
    human = load_robot("human")
    kw = dict(ipopt_options=dict(max_wall_time=wall), **(settings or {}))
    if speed is not None:
        kw["speed"] = speed
    first = None
    if restart_from is not None:  # the restart at the cap, from the earlier pass's last point alone
        first = GaitResult.load(Path(restart_from) / f"{kind}_{seed:03d}.npz")
        if first.status != AT_THE_CAP:
            first.save(path)
            return kind, seed, str(path)
        kw["initial_guess"] = first.x
    if kind == "symmetric":
        g = solve_gait(Flat(), seed=seed, robot=human, d_min=d_min, **kw)
    elif kind == "two_step":
        g = solve_gait(Flat(), seed=seed, robot=human, sequence="two_step", d_min=2 * d_min, **kw)
    else:
        g = solve_gait(Flat(), seed=seed, robot=human, sequence="two_step", d_min=2 * d_min, passive=law, **kw)
    assert isinstance(g, GaitResult)
    if first is not None:  # the two solves logged and summed as solve_gait's restart does
        g.stats["restarts"] = [restart_entry(first), restart_entry(g)]
        g.iterations += first.iterations; g.solve_time += first.solve_time
        g.seed = first.seed
        g.settings["restarts_at_cap"] = 1  # what the two solves together are
    g.save(path)
    return kind, seed, str(path)


def asym(a, b):
    return float(2 * abs(a - b) / (a + b)) if (a + b) > 0 else float("nan")


def describe(g, walk: int = 0) -> dict:
    """The figures of one gait (module docstring); ``walk`` > 0: walked that many steps too."""
    import numpy as np
    from amber_opt import verify
    from amber_opt.hermite_simpson import power_integrals
    r = g.robot()
    rep = verify(g)
    row = dict(status=g.status, success=bool(g.success), iterations=int(g.iterations),
               solve_time=float(g.solve_time), cot=float(g.cot), verified=bool(rep.ok),
               verify_failed=[c.name for c in rep.checks if not c.passed])
    if not g.success:
        return row
    row.update(cot_motion=float(g.cot_motion), speed=float(g.speed))
    dur = [float(d) for d in g.durations]
    starts = np.r_[0, np.cumsum(g.nodes)]
    names = r._actuated_names()
    sub = int(g.settings.get("power_subintervals", 2))
    legs = {"l": [i for i, n in enumerate(names) if n.startswith("l_")],
            "r": [i for i, n in enumerate(names) if n.startswith("r_")]}
    from amber_opt.nlp.settings import costed_actuators
    driven = set(costed_actuators(r, g.settings.get("passive")).tolist())
    work = {}
    for leg, idx in legs.items():  # the actuators' work: a passive joint's is its spring's (``ankle``)
        idx = [i for i in idx if i in driven]
        act = np.asarray(r.actuated)[idx]
        w = power_integrals(g.u[:, idx], g.v[:, act], g.dt, g.nodes, a_act=g.a[:, act], sub=sub)
        work[leg] = dict(positive=float(w["positive"]), abs=float(w["abs"]))
    ank = {}
    for leg in legs:
        i = names.index(f"{leg}_ankle")
        w = power_integrals(g.u[:, [i]], g.v[:, [r.actuated[i]]], g.dt, g.nodes, a_act=g.a[:, [r.actuated[i]]], sub=sub)
        ank[leg] = dict(positive=float(w["positive"]), negative=float(w["negative"]))
    if len(g.nodes) == 4:  # one step: the legs swap, so a period of two steps has each leg's figures twice
        steps = [dict(length=float(g.step_length), duration=sum(dur), single=dur[0] + dur[1], double=dur[2] + dur[3])] * 2
        total = {k: work["l"][k] + work["r"][k] for k in ("positive", "abs")}
        work = {"l": total, "r": total}
        ank_total = {k: ank["l"][k] + ank["r"][k] for k in ("positive", "negative")}
        ank = {"l": ank_total, "r": ank_total}
    else:
        x = g.q[:, 0]
        mid = starts[4]
        steps = [dict(length=float(x[mid - 1] - x[0]), duration=sum(dur[:4]), single=dur[0] + dur[1], double=dur[2] + dur[3]),
                 dict(length=float(x[-1] - x[mid]), duration=sum(dur[4:]), single=dur[4] + dur[5], double=dur[6] + dur[7])]
    if walk:
        from amber_opt.sim.validate import walk_test
        rec = walk_test(g, steps=walk).as_record()
        row.update({k: rec[k] for k in ("walks", "sim_steps", "sim_reason", "sim_cot", "sim_tracking")})
    row.update(steps=steps, work=work, ankle=ank,
               asymmetry=dict(length=asym(steps[0]["length"], steps[1]["length"]),
                              single=asym(steps[0]["single"], steps[1]["single"]),
                              positive_work=asym(work["l"]["positive"], work["r"]["positive"])))
    return row


def main(argv=None):
    from amber_opt.nlp.settings import PROSTHESIS_DAMPING, PROSTHESIS_REST, PROSTHESIS_STIFFNESS, prosthesis
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=4)
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--joint", default="r_ankle")
    p.add_argument("--stiffness", type=float, default=PROSTHESIS_STIFFNESS)
    p.add_argument("--damping", type=float, default=PROSTHESIS_DAMPING)
    p.add_argument("--rest", type=float, default=PROSTHESIS_REST)
    p.add_argument("--d-min", type=float, default=1.0, help="least COM travel per step (m; default 1.0)")
    p.add_argument("--speed", type=float, default=None, help="hold every gait's speed at V m/s (default: free)")
    p.add_argument("--walk", type=int, default=0, help="walk each converged gait STEPS steps in MuJoCo (default 0: off)")
    p.add_argument("--kinds", nargs="*", default=list(KINDS), choices=KINDS)
    p.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="NLP settings for every solve")
    p.add_argument("--restart-capped", default=None, metavar="DIR",
                   help="solve the gaits of DIR that stopped at the iteration cap again from their last point")
    p.add_argument("--cache", default=None, help="default /tmp/amber_opt_prosthesis[_speedV][_KEY-VALUE...]")
    p.add_argument("--out", default=str(HERE / "results" / "prosthesis"))
    a = p.parse_args(argv)
    settings = parse_kv(a.set)
    tag = "".join(f"_{k}-{v}" for k, v in sorted(settings.items())) + ("_restart" if a.restart_capped else "")
    if a.restart_capped and not Path(a.restart_capped).is_dir():
        p.error(f"--restart-capped: no directory {a.restart_capped!r}")
    single_thread_env()
    print(header(), flush=True)
    law = prosthesis(a.joint, a.stiffness, a.damping, a.rest)
    print(f"passive {law}, d_min {a.d_min} per step, speed {a.speed or 'free'}, "
          f"seeds {a.first_seed}..{a.first_seed + a.seeds - 1}"
          + (f", settings {settings}" if settings else "")
          + (f", restarting the capped gaits of {a.restart_capped}" if a.restart_capped else ""), flush=True)
    a.cache = a.cache or "/tmp/amber_opt_prosthesis" + ("" if a.speed is None else f"_speed{a.speed:g}") + tag
    Path(a.cache).mkdir(parents=True, exist_ok=True)
    out = Path(a.out); out.mkdir(parents=True, exist_ok=True)
    from amber_opt import GaitResult
    rows = []
    jobs = [(k, s) for s in range(a.first_seed, a.first_seed + a.seeds) for k in a.kinds]
    with ProcessPoolExecutor(a.workers) as ex:
        futs = [ex.submit(solve_one, k, s, law, a.d_min, a.cache, a.speed, WALL_TIME, settings, a.restart_capped)
                for k, s in jobs]
        for f in as_completed(futs):
            kind, seed, path = f.result()
            g = GaitResult.load(path)
            row = dict(kind=kind, seed=seed, **describe(g, a.walk))
            if "restarts" in g.stats:
                row["restarts"] = g.stats["restarts"]
            rows.append(row)
            if row["success"]:
                st = row["steps"]
                print(f"{kind:<10} seed {seed}: {row['status']}, {row['iterations']} it, verified {row['verified']}"
                      f"{' ' + str(row['verify_failed']) if row['verify_failed'] else ''}; COT of the motion "
                      f"{row['cot_motion']:.4f}, speed {row['speed']:.3f} m/s; steps {st[0]['length']:.3f} / "
                      f"{st[1]['length']:.3f} m, single support {st[0]['single']:.3f} / {st[1]['single']:.3f} s; "
                      f"positive work L {row['work']['l']['positive']:.1f} J, R {row['work']['r']['positive']:.1f} J"
                      + (f"; MuJoCo {row['sim_steps']} steps{' (' + row['sim_reason'] + ')' if row['sim_reason'] else ''}"
                         if a.walk else ""), flush=True)
            else:
                print(f"{kind:<10} seed {seed}: {row['status']}", flush=True)
    rows.sort(key=lambda r: (r["seed"], KINDS.index(r["kind"])))
    name = ("prosthesis" if a.speed is None else f"prosthesis_speed{a.speed:g}") + tag + ".json"
    (out / name).write_text(json.dumps(dict(law=law, d_min=a.d_min, speed=a.speed, settings=settings,
                                            restart_capped=a.restart_capped, rows=rows), indent=1))
    print(f"wrote {out / name}")


if __name__ == "__main__":
    main()
