"""The study's analysis, from its stores (benchmarks/study200.py): works on a
study in progress (each terrain with the runs it has so far).

    python benchmarks/study200_report.py [--within 0.05] [--kmax 50] [--boot 2000]

Writes ``results/study200/report.md`` (per terrain: runs, converged, verified,
statuses, wall time; Table II from the best verified gait beside the paper's,
with its trends; the paper's Fig. 6 statements checked one by one; how many
random guesses a user needs; the distinct local optima) and
``results/study200/fig6.png`` (seven histograms, the paper's layout) and
``results/study200/p_within.png`` (probability that k guesses find a gait
within 5 % of the best COT, bootstrap over the runs).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header  # noqa: E402

HERE = Path(__file__).resolve().parent
OUT = HERE / "results" / "study200"


def p_within(cots_ok, n_runs, best, within, kmax, boot, rng):
    """P(at least one of k guesses gives a verified gait within ``within`` of ``best``), k = 1..kmax:
    bootstrap over the runs (each run a success or not), with a 90 % interval."""
    hit = np.zeros(n_runs, bool)
    hit[: len(cots_ok)] = np.asarray(cots_ok) <= best * (1 + within)
    ks = np.arange(1, kmax + 1)
    # resample the runs, then P(k) = 1 - (1 - share)^k for each resample (guesses drawn with replacement)
    shares = rng.choice(hit, size=(boot, n_runs), replace=True).mean(axis=1)
    P = 1 - (1 - shares[:, None]) ** ks[None, :]
    return ks, P.mean(axis=0), np.percentile(P, 5, axis=0), np.percentile(P, 95, axis=0), float(hit.mean())


def optima(recs, cot_rtol=0.01, dur_tol=0.005):
    """Group converged gaits whose COT agree within ``cot_rtol`` and domain durations within
    ``dur_tol`` s (single linkage); groups sorted by COT."""
    ok = sorted(recs, key=lambda r: r["cot"])
    groups = []
    for r in ok:
        d = np.array(r["durations"])
        for g in groups:
            if any(abs(r["cot"] - o["cot"]) <= cot_rtol * o["cot"] and np.abs(d - np.array(o["durations"])).max()
                   <= dur_tol for o in g):
                g.append(r)
                break
        else:
            groups.append([r])
    return sorted(groups, key=lambda g: min(x["cot"] for x in g))


def refinement_table(sweeps) -> list:
    """Between-node refinement per terrain (records with a ``refined`` count, version 0.8.0 on):
    how many runs were solved again once or twice, and how those ended."""
    lines = []
    for name, r in sweeps.items():
        recs = [x for x in r.records if x.get("refined") is not None]
        if not recs:
            continue
        again = [x for x in recs if x["refined"] > 0]
        once = sum(x["refined"] == 1 for x in again)
        conv = [x for x in again if x["success"]]
        lines.append(f"| {name} | {len(recs)} | {len(again)} ({once} once, {len(again) - once} twice) | "
                     f"{len(conv)} | {sum(bool(x['verified']) for x in conv)} | {len(again) - len(conv)} |")
    if not lines:
        return []
    return ["", "Between-node refinement (`Settings.refine`): runs whose converged gait failed the dense "
            "between-node check and were solved again:", "",
            "| terrain | runs with the field | solved again | then converged | then verified | "
            "then failed (a run lost to refinement) |", "|---|---|---|---|---|---|"] + lines


def walking_table(sweeps) -> list:
    """Per terrain of a study made with ``--simulate N`` (records with ``walks``): how many converged
    and verified runs walked N steps in MuJoCo, whether the best verified gait is among them, the best
    walking gait (its COT and its rank among the verified), and why the others stopped."""
    lines = []
    for name, r in sweeps.items():
        steps = r.params.get("simulate")
        if not steps:
            continue
        ver = sorted(r.verified, key=lambda x: x["cot"])
        walk = [x for x in ver if x.get("walks")]
        reasons: dict = {}
        for x in ver:
            if not x.get("walks"):
                # the first anomaly before the fall (records from version 0.12.0), else the fall rule
                why = x.get("sim_cause") or (x.get("sim_reason") or "?").split(" (")[0]
                why = "hip collapsed" if why.startswith("hip ") else ("torso pitch" if "pitch" in why else why)
                reasons[why] = reasons.get(why, 0) + 1
        best = ver[0] if ver else None
        bw = walk[0] if walk else None
        rank = ver.index(bw) + 1 if bw else None
        lines.append(f"| {name} | {steps} | {len(r.converged)} | {len(ver)} | {len(walk)}/{len(ver)} "
                     f"({100 * len(walk) / max(1, len(ver)):.0f} %) | "
                     + ("-" if best is None else f"{best['cot']:.4f} ({'walks' if best.get('walks') else 'falls'})")
                     + " | " + ("none" if bw is None else f"{bw['cot']:.4f} (rank {rank}, run {bw['index']})")
                     + " | " + (", ".join(f"{k} {v}" for k, v in sorted(reasons.items(), key=lambda kv: -kv[1]))
                                or "-") + " |")
    if not lines:
        return []
    return ["", "## Walking in MuJoCo (`simulate=N`: every converged run walked N steps, default controller)", "",
            "| terrain | steps | converged | verified | verified that walk | best verified COT | best walking COT "
            "(rank among verified) | why the others stopped |", "|---|---|---|---|---|---|---|---|"] + lines


def unconverged_table(sweeps) -> list:
    """Where the runs that did not converge stopped, beside the converged runs: their last
    iterate's feasibility, speed, domain durations and NLP COT (medians), so that a basin the
    solver crawls in shows as a different gait, not only as a status."""
    def med(xs, f):
        vals = [f(x) for x in xs]
        return float(np.median(vals)) if vals else float("nan")

    def cells(xs):
        d = np.median(np.array([x["durations"] for x in xs], float), axis=0) if xs else []
        return (f"{med(xs, lambda x: x['speed']):.2f} | [{', '.join(f'{v:.3f}' for v in d)}] | "
                f"{med(xs, lambda x: x.get('cot_reported', x['cot'])):.4f}")

    out = []
    for name, r in sweeps.items():
        bad = [x for x in r.records if not x["success"] and x.get("durations")]
        if not bad:
            continue
        viol = med(bad, lambda x: x["max_violation"] if x.get("max_violation") is not None else np.nan)
        iters = med(bad, lambda x: x["iterations"])
        out.append(f"| {name} | {len(bad)} | {iters:.0f} | {viol:.1e} | {cells(bad)} | {cells(r.converged)} |")
    if not out:
        return []
    return ["", "## Where the unconverged runs stopped", "",
            "Runs that ended without converging (status other than success), their last iterate beside the "
            "converged runs: medians of the iterations, the largest constraint violation, the speed (m/s), "
            "the domain durations (s) and the NLP's COT.", "",
            "| terrain | unconverged | iterations | largest violation | speed | durations | COT (NLP) | "
            "converged: speed | durations | COT (NLP) |", "|---|---|---|---|---|---|---|---|---|---|"] + out


def kernels_table(sweeps) -> list:
    """Runs per terrain by the OpenBLAS kernels they were solved with (``blas_kernels``)."""
    sets = {}
    for name, r in sweeps.items():
        for x in r.records:
            k = x.get("blas_kernels")
            key = "not recorded" if not k else ", ".join(sorted(set(k.values()), key=str))
            sets.setdefault(key, {}).setdefault(name, []).append(x["index"])
    out = ["", "## Kernels", "",
           "Runs by the OpenBLAS kernels they were solved with (`blas_kernels`; runs before amber_opt "
           "pinned the kernels have none recorded: benchmarks/README.md, \"The study of record\").", "",
           "| kernels | " + " | ".join(sweeps) + " |", "|---|" + "---|" * len(sweeps)]
    for key, per in sorted(sets.items()):
        cells = []
        for name in sweeps:
            idx = sorted(per.get(name, []))
            cells.append(f"{len(idx)} (runs {idx[0]}-{idx[-1]})" if idx else "0")
        out.append(f"| {key} | " + " | ".join(cells) + " |")
    return out


def variants_of(path):
    """COT variants of a stored gait (recomputed from its x through its own NLP)."""
    from amber_opt import GaitNLP, GaitResult
    from amber_opt.solve import cot_variants
    g = GaitResult.load(path)
    nlp = GaitNLP(g.terrain, nodes=g.nodes, robot=g.robot(),
                  **{k: (tuple(v) if isinstance(v, list) else v) for k, v in g.settings.items()})
    return cot_variants(nlp, g.x)


def main(argv=None):
    from amber_opt import plots
    from amber_opt.study import PAPER, slug, trends
    from amber_opt.sweep import load_sweep
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--within", type=float, default=0.05)
    p.add_argument("--kmax", type=int, default=200)
    p.add_argument("--boot", type=int, default=2000)
    p.add_argument("--out", default=None, help="study directory (default benchmarks/results/study200)")
    a = p.parse_args(argv)
    if a.out:
        globals()["OUT"] = Path(a.out).resolve()
    print(header())
    rng = np.random.default_rng(0)
    chunks = [json.loads(line) for line in (OUT / "chunks.jsonl").read_text().splitlines()] \
        if (OUT / "chunks.jsonl").exists() else []
    sweeps, rows, md = {}, [], ["# The study at the paper's scale (results so far)", "", "```", header(), "```", "",
                                "Every COT here is the COT of the motion (`cot_motion`: Eq. 11 on the motion "
                                "between the nodes) of gaits that pass every `verify()` check.", ""]
    md += ["| terrain | runs | converged | verified (of converged) | statuses | wall of its runs | "
           "median solve time | COT best verified / median / max | paper best |", "|---|---|---|---|---|---|---|---|---|"]
    curves = {}
    opt_lines = []
    for name in PAPER:
        store = OUT / "store" / slug(name)
        if not (store / "sweep.json").exists():
            continue
        r = load_sweep(store)
        for x in r.records:  # every COT below is of the motion (Eq. 11 between the nodes), where recorded
            cm = x.get("cot_motion")
            if cm is not None and cm == cm:
                x["cot_reported"], x["cot"] = x["cot"], cm
        if not r.records:
            continue
        sweeps[name] = r
        ok, ver = r.converged, r.verified
        wall = sum(c["wall"] for c in chunks if c["terrain"] == name)
        workers = sorted({c["workers"] for c in chunks if c["terrain"] == name})
        wk = "/".join(str(w) for w in workers) + (" worker" if workers == [1] else " workers")
        wall_cell = f"{wall / 60:.0f} min ({wk})" if workers else "- (no chunk recorded yet)"
        med_t = float(np.median([x["solve_time"] for x in r.records if x["solve_time"] == x["solve_time"]]))
        cots = np.array([x["cot"] for x in ver])
        best = min(ver, key=lambda x: x["cot"]) if ver else None
        st = ", ".join(f"{k} {v}" for k, v in sorted(r.counts().items()))
        share = f"{len(ver)}/{len(ok)} ({100 * len(ver) / max(1, len(ok)):.0f} %)"
        fails = {}
        for x in ok:
            for f in x.get("verify_failed") or []:
                fails[f] = fails.get(f, 0) + 1
        if fails:
            share += " fails: " + ", ".join(f"{k} {v}" for k, v in sorted(fails.items()))
        md.append(f"| {name} | {r.n} | {len(ok)} | {share} | {st} | {wall_cell} | {med_t:.1f} s | "
                  + (f"{cots.min():.4f} / {np.median(cots):.4f} / {cots.max():.4f}" if len(cots) else "-")
                  + f" | {PAPER[name][0]:.3f} |")
        rows.append(dict(terrain=name, cot_min=None if best is None else best["cot"],
                         durations=None if best is None else best["durations"], dt=None if best is None else best["dt"],
                         step_time=None if best is None else float(sum(best["durations"])),
                         speed=None if best is None else best["speed"], runs=r.n, converged=len(ok),
                         verified=len(ver), paper=PAPER[name]))
        if best is not None:
            ks, P, lo, hi, share_hit = p_within([x["cot"] for x in ver], r.n, best["cot"], a.within, a.kmax, a.boot, rng)
            curves[name] = (ks, P, lo, hi)
            k90 = int(ks[np.argmax(P >= 0.9)]) if (P >= 0.9).any() else None
            rows[-1].update(share_within=share_hit, k90=k90)
        for crt, dtol in ((0.01, 0.005), (0.05, 0.05)):
            groups = optima(ok, crt, dtol)
            opt_lines.append(f"* **{name}**, COT within {100 * crt:.0f} % and durations within {1000 * dtol:.0f} ms: "
                             f"{len(groups)} groups among {len(ok)} converged gaits; the largest: "
                             + "; ".join(f"{len(g)} x COT {min(x['cot'] for x in g):.4f}-{max(x['cot'] for x in g):.4f} "
                                         f"dur [{', '.join(f'{d:.3f}' for d in g[0]['durations'])}]"
                                         for g in sorted(groups, key=len, reverse=True)[:3]))
    if not sweeps:
        print("no study stores yet")
        return
    md += refinement_table(sweeps)
    md += walking_table(sweeps)
    md += unconverged_table(sweeps)
    md += kernels_table(sweeps)
    md += ["", "## Table II: best verified gait per terrain beside the paper's", "",
           "| terrain | COT ours / paper | step time ours / paper (s) | speed (m/s) | dt per domain (s) |",
           "|---|---|---|---|---|"]
    for row in rows:
        if row["cot_min"] is None:
            md.append(f"| {row['terrain']} | none verified / {row['paper'][0]:.3f} | - / {row['paper'][1]:.2f} | - | - |")
            continue
        md.append(f"| {row['terrain']} | {row['cot_min']:.4f} / {row['paper'][0]:.3f} | {row['step_time']:.2f} / "
                  f"{row['paper'][1]:.2f} | {row['speed']:.3f} | [{', '.join(f'{d:.3g}' for d in row['dt'])}] |")
    md += ["", "COT of the best verified gaits (the three kept in `best/`) in other definitions "
           "(`GaitResult.cot_variants`): positive actuator work only, and Eq. 11 plus the kinetic energy "
           "the impacts dissipate:", "",
           "| terrain | gait | COT Eq. 11 | positive work only | with impact losses | impact loss (J) | paper |",
           "|---|---|---|---|---|---|---|"]
    impact_rows = []
    for row in rows:
        for path in sorted((OUT / "best").glob(f"{slug(row['terrain'])}_*.npz")):
            cv = variants_of(path)
            md.append(f"| {row['terrain']} | {path.stem} | {cv['eq11']:.4f} | {cv['positive_work']:.4f} | "
                      f"{cv['with_impact_losses']:.4f} | {cv['impact_loss']:.1f} | {row['paper'][0]:.3f} |")
            if path.stem.endswith("_0"):
                impact_rows.append(dict(row, cot_min=cv["with_impact_losses"]))
    if impact_rows:
        md += ["", "The paper's trends on the best gaits' COT with impact losses:", ""]
        for t in trends(impact_rows) or [dict(trend="none can be checked yet", holds=None, values={})]:
            md.append(f"* {'-' if t['holds'] is None else ('holds' if t['holds'] else 'FAILS')}: {t['trend']} "
                      f"({', '.join(f'{k} {v:.4g}' for k, v in t['values'].items())})")
    md += ["", "The paper's trends on our best verified gaits:", ""]
    tr = trends(rows)
    if not tr:
        md.append("* none can be checked yet from the terrains finished so far")
    for t in tr:
        md.append(f"* {'holds' if t['holds'] else 'FAILS'}: {t['trend']} "
                  f"({', '.join(f'{k} {v:.4g}' for k, v in t['values'].items())})")
    # Fig. 6 statements
    md += ["", "## The paper's Fig. 6 statements, one by one", ""]
    if "flat" in sweeps:
        c = sweeps["flat"].cots
        md.append(f"* flat: more than half of the 200 guesses reach COT < 0.2 (paper: > 100 of 200): ours "
                  f"{int((c < 0.2).sum())} of {sweeps['flat'].n} runs ({'holds' if (c < 0.2).sum() > sweeps['flat'].n / 2 else 'fails'})")
    low = {k: float(np.mean(v.cots < 0.2)) * len(v.cots) / v.n for k, v in sweeps.items()}
    for a_, b_ in (("ramp:-0.1", "ramp:-0.2"),):
        if a_ in low and b_ in low and "flat" in low:
            md.append(f"* steeper descents give more low-COT gaits: share of runs below 0.2: flat {low['flat']:.2f}, "
                      f"{a_} {low[a_]:.2f}, {b_} {low[b_]:.2f}")
    spread = {}
    for name, r in sweeps.items():
        c = r.cots
        if len(c) > 5:
            q = np.percentile(c, [10, 90])
            spread[name] = q[1] / q[0]
    for group, text in ((("ramp:0.1", "ramp:0.2"), "ascents give flatter histograms than flat ground"),
                        (("stairs:-0.1,0.5", "stairs:0.08,0.5"), "stairs give flatter histograms than flat ground")):
        have = [g for g in group if g in spread]
        if have and "flat" in spread:
            holds = all(spread[g] > spread["flat"] for g in have)
            md.append(f"* {text} (spread 90/10 of converged COT): flat {spread['flat']:.2f}, "
                      + ", ".join(f"{g} {spread[g]:.2f}" for g in have) + f" ({'holds' if holds else 'fails'})")
    for name, r in sweeps.items():
        c = r.cots
        if len(c) > 5:
            q = np.percentile(c, [10, 50, 90])
            md.append(f"* {name}: converged COT 10/50/90 % = {q[0]:.3f} / {q[1]:.3f} / {q[2]:.3f} "
                      f"(spread 90/10 = {q[2] / q[0]:.2f}; a flatter histogram is a larger spread)")
    md += ["", f"## How many random guesses a user needs (within {100 * a.within:.0f} % of the best verified COT)", "",
           "| terrain | share of runs within | P(k=1) | P(k=10) | P(k=50) | P(k=200) | k for P >= 0.9 |",
           "|---|---|---|---|---|---|---|"]
    for row in rows:
        if row["terrain"] in curves:
            ks, P, lo, hi = curves[row["terrain"]]
            def at(k):
                i = min(k, len(P)) - 1
                return f"{P[i]:.2f} [{lo[i]:.2f}, {hi[i]:.2f}]"
            md.append(f"| {row['terrain']} | {row['share_within']:.3f} | {at(1)} | {at(10)} | {at(50)} | {at(200)} | "
                      f"{row['k90'] if row['k90'] else '> ' + str(a.kmax)} |")
    md += ["", "(bootstrap over the runs, 90 % intervals in brackets; a run that did not converge or did not "
           "verify counts as a miss)", "", "## Distinct local optima", ""] + opt_lines
    if len(sweeps) == len(PAPER) and len({r.n for r in sweeps.values()}) == 1:  # every terrain at the same n
        md[0] = f"# The study at the paper's scale ({next(iter(sweeps.values())).n} runs on each terrain)"
    (OUT / "report.md").write_text("\n".join(md) + "\n")
    plots.cot_histogram(sweeps, out=OUT / "fig6.png", paper_best={k: v[0] for k, v in PAPER.items()})
    plt = plots.pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for name, (ks, P, lo, hi) in curves.items():
        ax.plot(ks, P, label=name)
        ax.fill_between(ks, lo, hi, alpha=0.15)
    ax.set_xlabel("random guesses k"); ax.set_ylabel(f"P(a gait within {100 * a.within:.0f} % of the best)")
    ax.set_ylim(0, 1.02); ax.grid(alpha=0.3); ax.legend(fontsize=8)
    fig.tight_layout(); fig.savefig(OUT / "p_within.png", dpi=120)
    print((OUT / "report.md").read_text())
    print(f"wrote {OUT / 'report.md'}, {OUT / 'fig6.png'}, {OUT / 'p_within.png'}")


if __name__ == "__main__":
    main()
