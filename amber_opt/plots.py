"""Figures (matplotlib, Agg backend): each function returns its Figure and,
given ``out``, writes it (PNG, SVG, PDF by the suffix).

* :func:`cot_histogram`: the paper's Fig. 6, COT of converged runs per terrain;
* :func:`overview`: walking tiles, joint angles and normal forces in one figure;
* :func:`joints`: joint angles, torso pitch and torques against time, domains shaded;
* :func:`phase`: q against v per joint (Fig. 5);
* :func:`tiles`: walking tiles, stick figures on the terrain (Fig. 4);
* :func:`forces`: contact forces in the surface frame and friction-cone margin;
* :func:`animate`: a GIF of several steps;
* :func:`library_map`, :func:`cot_speed`: a gait library's COT of the motion over its grid, and
  against speed per terrain.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def pyplot():
    """matplotlib.pyplot on a headless backend (Agg) unless a file backend is in use."""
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
    """label -> sweep result from one result, a dict or a list. A sweep result
    is anything with ``cots()`` and ``terrain`` (:class:`amber_opt.sweep.SweepResult`);
    stores on disk are loaded by the caller (:func:`amber_opt.sweep.load_sweep`)."""
    def is_sweep(r):
        return hasattr(r, "cots") and hasattr(r, "terrain")
    if is_sweep(results):
        results = [results]
    items = list(results.items()) if isinstance(results, dict) else [(None, r) for r in results]
    out = {}
    for label, r in items:
        if isinstance(r, (str, Path)):
            raise TypeError(f"results: got the path {str(r)!r}; load a store with amber_opt.load_sweep first")
        if not is_sweep(r):
            raise TypeError(f"results: expected SweepResults, got {type(r).__name__}")
        out[label if label is not None else repr(r.terrain)] = r
    if not out:
        raise ValueError("results: nothing to plot")
    return out


def cot_histogram(results, out=None, bins: int = 25, cot_range=None, ncols: int | None = None,
                  paper_best: dict | None = None):
    """Fig. 6: one panel per terrain, COT bins of the converged runs (and, for a
    sweep made with ``simulate=N``, of those that walked, drawn on top).

    Parameters
    ----------
    results : SweepResult, dict of label -> SweepResult, or list of SweepResult
    out : path, optional
        File to write (.png, .svg, .pdf).
    bins : int, default 25
        Bins over ``cot_range``; converged runs above the range are counted in
        the last bin and stated in the panel.
    cot_range : (lo, hi), optional
        Default: from 0 to 1.1 times the largest COT (or paper value) over all
        panels, the same for every panel so that shapes compare.
    paper_best : dict of label -> float, optional
        The paper's best COT per panel, drawn as a dashed line.
    """
    plt = pyplot()
    sweeps = _as_sweeps(results)
    k = len(sweeps)
    ncols = ncols or min(k, 4 if k > 4 else k)
    nrows = math.ceil(k / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.6 * ncols, 2.9 * nrows), squeeze=False)
    if cot_range is None:
        tops = [float(r.cots.max()) for r in sweeps.values() if len(r.cots)]
        tops += [float(v) for k, v in (paper_best or {}).items() if k in sweeps]
        cot_range = (0.0, 1.1 * max(tops + [0.1]))
    edges = np.linspace(cot_range[0], cot_range[1], bins + 1)
    for ax, (label, r) in zip(axes.ravel(), sweeps.items()):
        c = r.cots
        above = int(np.sum(c > cot_range[1]))
        ax.hist(np.clip(c, cot_range[0], cot_range[1]), bins=edges, color="#3b6ea8", edgecolor="white",
                label="converged")
        walked = None
        if r.params.get("simulate"):  # a sweep that walked its gaits: those that walked, on top
            walked = np.array([x["cot"] for x in r.walking])
            ax.hist(np.clip(walked, cot_range[0], cot_range[1]), bins=edges, color="#e08a2c", edgecolor="white",
                    label=f"walked {r.params['simulate']} steps")
            ax.legend(fontsize=7, loc="upper left")
        failed = r.n - len(c)
        ax.set_title(f"{label}\n{len(c)}/{r.n} converged", fontsize=9)
        ax.set_xlabel("cost of transport (-)")
        ax.set_ylabel("runs")
        ax.set_xlim(*cot_range)
        lines = []
        if len(c):
            lines.append(f"best {c.min():.3f}, median {np.median(c):.3f}")
        if walked is not None:
            lines.append(f"{len(walked)} walked" + (f", best {walked.min():.3f}" if len(walked) else ""))
        if above:
            lines.append(f"{above} above {cot_range[1]:g} (last bin)")
        if failed:
            st = {s: v for s, v in r.counts().items() if s != "Solve_Succeeded"}
            lines.append(f"{failed} not converged:")
            lines += [f"  {v} {s}" for s, v in sorted(st.items(), key=lambda kv: -kv[1])[:3]]
        ax.text(0.97, 0.62, "\n".join(lines), transform=ax.transAxes, ha="right", va="top", fontsize=7,
                bbox=dict(boxstyle="round", fc="white", ec="0.8"))
        if paper_best and label in paper_best:
            ax.axvline(paper_best[label], color="k", ls="--", lw=1)
            ax.text(paper_best[label], ax.get_ylim()[1] * 0.97, " paper\n best", fontsize=7, va="top", ha="left")
    for ax in axes.ravel()[k:]:
        ax.set_visible(False)
    fig.tight_layout()
    return _save(fig, out)


# ------------------------------------------------------------------ gaits
DOMAIN_COLORS = ("#e8eef7", "#f7efe2", "#e9f4e6", "#f5e4ec", "#eeeeee")


def _robot(gait):
    return gait.robot()


def _domain_bands(ax, gait, labels=True):
    """Shade each domain's time span and mark its boundaries."""
    starts = np.r_[0, np.cumsum(gait.nodes)]
    for n in range(len(gait.nodes)):
        t0, t1 = gait.t[starts[n]], gait.t[starts[n + 1] - 1]
        ax.axvspan(t0, t1, color=DOMAIN_COLORS[n % len(DOMAIN_COLORS)], zorder=0, lw=0)
        ax.axvline(t1, color="0.6", lw=0.6, ls=":", zorder=1)
        if labels:
            ax.text((t0 + t1) / 2, 1.0, f"D{n + 1}", transform=ax.get_xaxis_transform(), ha="center", va="bottom",
                    fontsize=7, color="0.35")


def _title(gait):
    return (f"{gait.terrain!r}: COT {gait.cot:.3f}, {gait.speed:.2f} m/s, step {gait.step_time:.2f} s"
            f"{'' if gait.success else '  [NOT CONVERGED: ' + gait.status + ']'}")


def _dense(gait, samples: int = 16):
    """The motion between the nodes for plotting: t, q (cubic through (q, v)) and u (quadratic
    through each interval's three nodes), ``samples`` points per interval."""
    from .hermite_simpson import hermite, quadratic_weights
    from .motion import intervals
    s = np.linspace(0.0, 1.0, samples + 1)
    w = quadratic_weights(s)
    T, Q, U = [], [], []
    for _, k0, km, k1 in intervals(gait.nodes):
        h = gait.t[k1] - gait.t[k0]
        T.append(gait.t[k0] + h * s)
        Q.append(hermite(gait.q[k0], gait.v[k0], gait.q[k1], gait.v[k1], h, s))
        U.append(w[0][:, None] * gait.u[k0] + w[1][:, None] * gait.u[km] + w[2][:, None] * gait.u[k1])
        T.append([np.nan]); Q.append(np.full((1, gait.q.shape[1]), np.nan)); U.append(np.full((1, gait.u.shape[1]), np.nan))
    return np.concatenate(T), np.vstack(Q), np.vstack(U)


def joints(gait, out=None):
    """Joint angles, torso pitch and torques against time, domains shaded: the motion between
    the nodes as lines (q on its cubic, u on its quadratic), the nodes as dots; each joint
    keeps one colour in both panels (left leg solid, right leg dashed)."""
    plt = pyplot()
    from .export import column_names
    r = _robot(gait)
    qn, _, _, _ = column_names(r, gait)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    color = {i: colors[(i - 2) % len(colors)] for i in range(2, len(qn))}
    style = {i: "--" if qn[i].startswith("r_") else "-" for i in range(2, len(qn))}
    T, Q, U = _dense(gait)
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax = axes[0]
    _domain_bands(ax, gait)
    for i in range(2, len(qn)):
        ax.plot(T, Q[:, i], lw=1.3, color=color[i], ls=style[i], label=qn[i])
        ax.plot(gait.t, gait.q[:, i], ".", ms=2.5, color=color[i])
    ax.set_ylabel("angle (rad)")
    ax.legend(ncol=4, fontsize=7, loc="lower left")
    ax.set_title(_title(gait), fontsize=9, pad=14)
    ax = axes[1]
    _domain_bands(ax, gait, labels=False)
    for k, i in enumerate(r.actuated):
        ax.plot(T, U[:, k], lw=1.2, color=color[i], ls=style[i], label=qn[i])
        ax.plot(gait.t, gait.u[:, k], ".", ms=2.5, color=color[i])
    lim = float(np.max(r.torque_limit))
    for y in (lim, -lim):
        ax.axhline(y, color="r", lw=0.6, ls=":")
    ax.text(0.995, lim, f"torque limit +-{lim:g} N m", transform=ax.get_yaxis_transform(), ha="right", va="bottom",
            fontsize=7, color="r")
    ax.set_ylabel("torque (N m)")
    ax.set_xlabel("time (s)")
    ax.legend(ncol=3, fontsize=7, loc="lower left")
    fig.tight_layout()
    return _save(fig, out)


def phase(gait, out=None):
    """Phase portraits, q against v per actuated joint (the paper's Fig. 5)."""
    plt = pyplot()
    from .export import column_names
    r = _robot(gait)
    qn, _, _, _ = column_names(r, gait)
    act = list(r.actuated)
    fig, axes = plt.subplots(2, 3, figsize=(9, 5.5))
    starts = np.r_[0, np.cumsum(gait.nodes)]
    for ax, i in zip(axes.ravel(), act):
        for n in range(len(gait.nodes)):
            sl = slice(starts[n], starts[n + 1])
            ax.plot(gait.q[sl, i], gait.v[sl, i], ".-", ms=3, lw=1, label=f"D{n + 1}")
        # the relabelled other leg continues the same joint's orbit on the next step
        ax.set_xlabel(f"{qn[i]} (rad)"); ax.set_ylabel(f"d{qn[i]} (rad/s)")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(_title(gait), fontsize=9)
    fig.tight_layout()
    return _save(fig, out)


def forces(gait, out=None):
    """Contact forces (surface frame) and friction-cone margin mu F_n - |F_t|."""
    plt = pyplot()
    r = _robot(gait)
    t_, n_ = gait.terrain.frame()
    Fn = gait.contact_forces @ n_
    Ft = gait.contact_forces @ t_
    mu = gait.settings.get("mu", 0.6)
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for ax in axes:
        _domain_bands(ax, gait, labels=ax is axes[0])
    for c, name in enumerate(r.contact_frames):
        axes[0].plot(gait.t, Fn[:, c], lw=1.3, label=name)
        axes[1].plot(gait.t, Ft[:, c], lw=1.3, label=name)
        margin = np.where(Fn[:, c] > 1e-6, mu * Fn[:, c] - np.abs(Ft[:, c]), np.nan)
        axes[2].plot(gait.t, margin, lw=1.3, label=name)
    axes[0].axhline(r.weight, color="0.4", lw=0.6, ls="--")
    axes[0].text(gait.t[0], r.weight, " m g", fontsize=7, va="bottom")
    axes[0].set_ylabel("normal (N)"); axes[1].set_ylabel("tangential (N)")
    axes[2].set_ylabel(f"cone margin (N)\nmu F_n - |F_t|, mu={mu:g}")
    axes[2].axhline(0, color="r", lw=0.6)
    axes[2].set_xlabel("time (s)")
    axes[0].legend(ncol=4, fontsize=7)
    axes[0].set_title(_title(gait), fontsize=9, pad=14)
    fig.tight_layout()
    return _save(fig, out)


def skeleton(robot, q, sides: bool = False):
    """Polylines (list of (k, 2) arrays, world x z) of torso, legs and feet; with
    ``sides``, also each line's side ("torso", "left", "right", from the joint names)."""
    import pinocchio as pin
    m = robot.model
    d = m.createData()
    pin.forwardKinematics(m, d, np.asarray(q, float))
    pin.updateFramePlacements(m, d)
    P = [d.oMi[j].translation[[0, 2]] for j in range(m.njoints)]
    base = 3  # the pitch joint: the hip
    lines, side = [], []

    def side_of(j):
        n = m.names[j]
        return "left" if n.startswith("l_") else "right" if n.startswith("r_") else "torso"
    R = d.oMi[base].rotation
    top = d.oMi[base].translation + R @ np.array([0.0, 0.0, 0.5])
    lines.append(np.array([P[base], top[[0, 2]]])); side.append("torso")
    for j in range(base + 1, m.njoints):
        if m.parents[j] >= base:
            lines.append(np.array([P[m.parents[j]], P[j]])); side.append(side_of(j))
    pts = {robot.contact_frames[i]: d.oMf[fid].translation[[0, 2]] for i, fid in enumerate(robot.contact_frame_ids)}
    by_body = {}
    for i, b in enumerate(robot.contact_body):
        by_body.setdefault(b, []).append(pts[robot.contact_frames[i]])
    for b, ps in by_body.items():
        lines.append(np.array([P[b]] + ps + [P[b]])); side.append(side_of(b))
    return (lines, side) if sides else lines


def _terrain_line(ax, terrain, x0, x1):
    x = np.linspace(x0, x1, 800)
    real = terrain.literal() if hasattr(terrain, "literal") and not terrain.planar else terrain
    z = real.height(x)
    ax.fill_between(x, z, z.min() - 0.15, color="#d9d2c5", zorder=0)
    ax.plot(x, z, color="#6b5d4a", lw=1.2, zorder=1)


def _steps(gait, robot, steps):
    """The node configurations of each of ``steps`` steps (GaitResult.on_step)."""
    return [gait.on_step(s, gait.q) for s in range(steps)]


def tiles(gait, out=None, frames: int = 10, steps: int = 1):
    """Walking tiles: stick figures at evenly spaced instants on the terrain (Fig. 4)."""
    plt = pyplot()
    r = _robot(gait)
    Qs = _steps(gait, r, steps)
    fig, ax = plt.subplots(figsize=(min(14, 4 + 4 * steps), 3.8))
    cmap = plt.get_cmap("viridis")
    allx = []
    for s, Q in enumerate(Qs):
        t = gait.t + s * gait.t[-1]
        pick = np.unique(np.searchsorted(gait.t, np.linspace(0, gait.t[-1], frames), side="left").clip(0, len(t) - 1))
        for k, i in enumerate(pick):
            col = cmap((s * len(pick) + k) / max(1, steps * len(pick) - 1))
            for line, sd in zip(*skeleton(r, Q[i], sides=True)):
                ax.plot(line[:, 0], line[:, 1], color=col, lw=1.6 if sd == "torso" else 1.2, alpha=0.85,
                        ls="--" if sd == "right" else "-")
                allx.append(line[:, 0])
    allx = np.concatenate(allx)
    _terrain_line(ax, gait.terrain, allx.min() - 0.2, allx.max() + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)"); ax.set_ylabel("z (m)")
    ax.set_title(_title(gait) + f"  ({frames} instants per step, colour = time, right leg dashed)", fontsize=9)
    fig.tight_layout()
    return _save(fig, out)


def animate(gait, out, steps: int = 4, fps: int = 30):
    """A GIF of several steps (relabelled, advancing), headless (Pillow writer)."""
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ValueError(f"steps: expected an integer >= 1, got {steps!r}")
    r = _robot(gait)
    from .export import resample
    S = resample(gait, rate=fps)
    frames_q = np.concatenate([gait.on_step(s, S["q"]) for s in range(steps)])
    return animate_states(r, frames_q, gait.terrain, out, fps=fps, title=_title(gait),
                          label=lambda k: f"t = {k / fps:.2f} s, step {k // len(S['q']) + 1}/{steps}")


def animate_states(robot, Q, terrain, out, fps: int = 30, title: str = "", label=None):
    """A GIF of configurations ``Q`` (one per frame) on ``terrain``."""
    plt = pyplot()
    from matplotlib.animation import FuncAnimation, PillowWriter
    Q = np.asarray(Q, float)
    fig, ax = plt.subplots(figsize=(8, 3.6))
    xs, zs = Q[:, 0], Q[:, 1]
    follow = xs.max() - xs.min() > 4.0  # a long walk: the view follows the hip
    _terrain_line(ax, terrain, xs.min() - 0.8, xs.max() + 0.8)
    ax.set_xlim(xs.min() - 0.8, xs.max() + 0.8)
    if follow:
        zs = Q[:, 1] - terrain.height(xs)
    ground = terrain.height(np.array([xs.min() - 0.8, xs.max() + 0.8]))
    ax.set_ylim(min(-0.2, float(ground.min()) - 0.1), zs.max() + 0.7)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)"); ax.set_ylabel("z (m)")
    colours = {"torso": "#333333", "left": "#1f4e79", "right": "#d0702c"}
    lines = [ax.plot([], [], color=colours[sd], lw=2.2)[0] for sd in skeleton(robot, Q[0], sides=True)[1]]
    txt = ax.text(0.01, 0.95, "", transform=ax.transAxes, fontsize=8, va="top")
    ax.set_title(title, fontsize=9)

    def draw(k):
        for ln, seg in zip(lines, skeleton(robot, Q[k])):
            ln.set_data(seg[:, 0], seg[:, 1])
        txt.set_text(label(k) if label else f"t = {k / fps:.2f} s")
        if follow:
            x = Q[k, 0]
            g = float(terrain.height(np.array([x]))[0])
            ax.set_xlim(x - 1.6, x + 1.6)
            ax.set_ylim(g - 0.3, g + 1.5)
        return lines + [txt]
    anim = FuncAnimation(fig, draw, frames=len(Q), blit=not follow)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return out


def overview(gait, out=None, frames: int = 9):
    """One figure to look at first: walking tiles, joint angles, normal forces."""
    plt = pyplot()
    from .export import column_names
    r = _robot(gait)
    qn, _, _, _ = column_names(r, gait)
    fig = plt.figure(figsize=(9, 8.2))
    gs = fig.add_gridspec(3, 1, height_ratios=[1.25, 1, 0.8])
    ax = fig.add_subplot(gs[0])
    cmap = plt.get_cmap("viridis")
    pick = np.unique(np.searchsorted(gait.t, np.linspace(0, gait.t[-1], frames)).clip(0, len(gait.t) - 1))
    xs = []
    for k, i in enumerate(pick):
        for line, sd in zip(*skeleton(r, gait.q[i], sides=True)):
            ax.plot(line[:, 0], line[:, 1], color=cmap(k / max(1, len(pick) - 1)), lw=1.6 if sd == "torso" else 1.2,
                    ls="--" if sd == "right" else "-")
            xs.append(line[:, 0])
    xs = np.concatenate(xs)
    _terrain_line(ax, gait.terrain, xs.min() - 0.15, xs.max() + 0.15)
    ax.set_aspect("equal"); ax.set_xlabel("x (m)"); ax.set_ylabel("z (m)")
    ax.set_title(_title(gait) + f"\nwalking tiles, {len(pick)} instants (colour = time, right leg dashed)", fontsize=9)
    ax = fig.add_subplot(gs[1])
    _domain_bands(ax, gait)
    for i in range(2, len(qn)):
        ax.plot(gait.t, gait.q[:, i], lw=1.4, label=qn[i], ls="-" if i < 6 else "--")
    ax.set_ylabel("angle (rad)"); ax.legend(ncol=4, fontsize=7, loc="lower left")
    ax2 = fig.add_subplot(gs[2], sharex=ax)
    _domain_bands(ax2, gait, labels=False)
    n_ = gait.terrain.frame()[1]
    Fn = gait.contact_forces @ n_
    for c, name in enumerate(r.contact_frames):
        ax2.plot(gait.t, Fn[:, c], lw=1.3, label=name)
    ax2.axhline(r.weight, color="0.4", lw=0.6, ls="--")
    ax2.set_ylabel("normal force (N)"); ax2.set_xlabel("time (s)"); ax2.legend(ncol=4, fontsize=7)
    fig.tight_layout()
    return _save(fig, out)


KINDS = {"overview": overview, "joints": joints, "phase": phase, "tiles": tiles, "forces": forces}


def plot_gait(gait, kind: str = "joints", out=None, **kw):
    """Dispatch by kind: overview | joints | phase | tiles | forces."""
    if kind not in KINDS:
        raise ValueError(f"kind: expected one of {', '.join(KINDS)} (or histogram for a sweep), got {kind!r}")
    return KINDS[kind](gait, out=out, **kw)


def _library_grid(lib):
    """(terrain labels, speeds, COT (T, S) with NaN where unusable, state (T, S): 0 usable and
    walking or not walked, 1 usable but falls, 2 no verified gait, 3 not built yet)."""
    T, S = len(lib.terrains), len(lib.speeds)
    cot = np.full((T, S), np.nan)
    state = np.full((T, S), 3)
    for e in lib.entries:
        i, j = lib.terrains.index(e.terrain), lib.speeds.index(e.speed)
        state[i, j] = 2
        if e.usable:
            cot[i, j] = e.cot_motion
            state[i, j] = 1 if e.walks is False else 0
    return list(lib.terrains), lib.speeds, cot, state


def library_map(lib, out=None):
    """A gait library's COT of the motion over terrain x speed (a heat map); cells with no
    verified gait crossed, gaits that fall in MuJoCo ringed."""
    plt = pyplot()
    labels, speeds, cot, state = _library_grid(lib)
    fig, ax = plt.subplots(figsize=(1.0 + 0.8 * len(speeds), 1.0 + 0.5 * len(labels)))
    im = ax.imshow(cot, origin="lower", aspect="auto", cmap="viridis")
    for i in range(len(labels)):
        for j in range(len(speeds)):
            if state[i, j] == 3:
                continue
            if state[i, j] == 2:
                ax.text(j, i, "x", ha="center", va="center", color="red", fontsize=14)
            else:
                ax.text(j, i, f"{cot[i, j]:.3f}", ha="center", va="center", color="w", fontsize=7)
                if state[i, j] == 1:
                    ax.add_patch(plt.Circle((j, i), 0.42, fill=False, color="red", lw=1.5))
    ax.set_xticks(range(len(speeds)), [f"{v:g}" for v in speeds])
    ax.set_yticks(range(len(labels)), labels)
    ax.set_xlabel("speed (m/s)")
    ax.set_title("COT of the motion (x: no verified gait; ringed: falls in MuJoCo; blank: not built)", fontsize=9)
    fig.colorbar(im, ax=ax, label="COT")
    return _save(fig, out)


def cot_speed(lib, out=None):
    """COT of the motion against speed, one line per terrain of a gait library; gaits that fall
    in MuJoCo hollow."""
    plt = pyplot()
    labels, speeds, cot, state = _library_grid(lib)
    fig, ax = plt.subplots(figsize=(6, 4))
    for i, lab in enumerate(labels):
        line, = ax.plot(speeds, cot[i], "-", label=lab)
        for j, v in enumerate(speeds):
            if state[i, j] < 2:
                ax.plot(v, cot[i, j], "o", color=line.get_color(), mfc="none" if state[i, j] == 1 else line.get_color())
    ax.set_xlabel("speed (m/s)")
    ax.set_ylabel("COT of the motion")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, out)
