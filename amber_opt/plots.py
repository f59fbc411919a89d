"""Figures (matplotlib, Agg backend): each function returns its Figure and,
given ``out``, writes it (PNG, SVG, PDF by the suffix).

* :func:`cot_histogram`: the paper's Fig. 6, COT of converged runs per terrain.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def _plt():
    import matplotlib
    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "cairo"):
        try:
            matplotlib.use("Agg", force=True)
        except Exception:  # pragma: no cover - a backend already in use
            pass
    import matplotlib.pyplot as plt
    return plt


def _save(fig, out):
    if out is not None:
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=120, bbox_inches="tight")
    return fig


def _as_sweeps(results) -> dict:
    """label -> SweepResult from a SweepResult, a dict, a list, or store paths."""
    from .sweep import SweepResult, load_sweep
    if isinstance(results, (SweepResult, str, Path)):
        results = [results]
    if isinstance(results, dict):
        items = list(results.items())
    else:
        items = [(None, r) for r in results]
    out = {}
    for label, r in items:
        if isinstance(r, (str, Path)):
            r = load_sweep(r)
        if not isinstance(r, SweepResult):
            raise TypeError(f"results: expected SweepResults or store directories, got {type(r).__name__}")
        out[label if label is not None else repr(r.terrain)] = r
    if not out:
        raise ValueError("results: nothing to plot")
    return out


def cot_histogram(results, out=None, bins: int = 20, cot_range=(0.0, 1.0), ncols: int | None = None,
                  paper_best: dict | None = None):
    """Fig. 6: one panel per terrain, COT bins of the converged runs.

    Parameters
    ----------
    results : SweepResult, dict of label -> SweepResult, list, or store paths
    out : path, optional
        File to write (.png, .svg, .pdf).
    bins : int, default 20
        Bins over ``cot_range``; converged runs above the range are counted in
        the last bin and stated in the panel.
    paper_best : dict of label -> float, optional
        The paper's best COT per panel, drawn as a dashed line.
    """
    plt = _plt()
    sweeps = _as_sweeps(results)
    k = len(sweeps)
    ncols = ncols or min(k, 4 if k > 4 else k)
    nrows = math.ceil(k / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.6 * ncols, 2.9 * nrows), squeeze=False)
    edges = np.linspace(cot_range[0], cot_range[1], bins + 1)
    for ax, (label, r) in zip(axes.ravel(), sweeps.items()):
        c = r.cots
        above = int(np.sum(c > cot_range[1]))
        ax.hist(np.clip(c, cot_range[0], cot_range[1]), bins=edges, color="#3b6ea8", edgecolor="white")
        failed = r.n - len(c)
        ax.set_title(f"{label}\n{len(c)}/{r.n} converged", fontsize=9)
        ax.set_xlabel("cost of transport (-)")
        ax.set_ylabel("runs")
        ax.set_xlim(*cot_range)
        lines = []
        if len(c):
            lines.append(f"best {c.min():.3f}, median {np.median(c):.3f}")
        if above:
            lines.append(f"{above} above {cot_range[1]:g} (last bin)")
        if failed:
            st = {s: v for s, v in r.counts().items() if s != "Solve_Succeeded"}
            lines.append(f"{failed} not converged:")
            lines += [f"  {v} {s}" for s, v in sorted(st.items(), key=lambda kv: -kv[1])[:3]]
        ax.text(0.97, 0.95, "\n".join(lines), transform=ax.transAxes, ha="right", va="top", fontsize=7,
                bbox=dict(boxstyle="round", fc="white", ec="0.8"))
        if paper_best and label in paper_best:
            ax.axvline(paper_best[label], color="k", ls="--", lw=1)
            ax.text(paper_best[label], ax.get_ylim()[1] * 0.5, " paper best", rotation=90, fontsize=7, va="center")
    for ax in axes.ravel()[k:]:
        ax.set_visible(False)
    fig.tight_layout()
    return _save(fig, out)
