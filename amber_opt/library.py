"""A gait library over terrain and speed: gaits solved by continuation from solved neighbours,
each verified and walked in MuJoCo, kept in one file, looked up by nearest entry or blended
between neighbours.

    lib = build_library([Ramp(-0.1), Flat(), Ramp(0.1)], speeds=[0.5, 0.7, 0.9], store="lib")
    lib.nearest(Ramp(0.05), 0.65).gait          # a GaitResult
    ref = lib.interpolate(Ramp(0.05), 0.65)     # q, v, u on a phase grid, for a controller

**The grid.** Terrains in the order given (neighbours are adjacent in the list; mixing kinds, a
ramp row beside a stairs row, is allowed but continuation across kinds is a bigger step), speeds
sorted. Every cell is solved at its speed (the ``speed`` setting, ``speed_tol`` from the build).

**Continuation.** The root cell (the terrain nearest flat ground, the speed in the middle) is
solved from ``restarts`` random guesses (in parallel, one task each) and the cheapest verified
gait kept; a random start solves the free-speed NLP first and the cell's speed from that gait.
Every other cell is solved from the gait of a solved neighbour at one grid step
(:func:`continuation_plan`: a neighbour in speed on the same terrain first, else a neighbour in
terrain at the same speed), with :data:`CONTINUATION_IPOPT`. The cells come in waves of equal grid
distance from the root; the cells of one wave are solved in parallel. A cell whose continuation
does not converge or does not verify is solved from random starts (seeds ``0 .. restarts - 1``),
the cheapest verified gait kept.

**What an entry holds.** Its gait, the record of every attempt (how it was started, status,
iterations, time), whether it verifies (:func:`amber_opt.verify`), and with ``walk_steps`` > 0
whether it walks that many steps in MuJoCo (:func:`amber_opt.sim.validate.walk_test`, the default
controller). Only verified entries are *usable*: :meth:`GaitLibrary.nearest` and
:meth:`GaitLibrary.interpolate` consider nothing else.

**Store and file.** The build is resumable: each finished cell is written at once, atomically,
to ``store/cells/`` (a GaitResult file with the entry's record in its header), and a build
called again with the same grid and settings solves only the missing cells; one with other
settings is refused. After every wave the whole library is written to ``store/library.npz``, one
file with the build's parameters, the machine, the versions and every entry (record and gait),
which :meth:`GaitLibrary.load` reads alone. A store holding only that file (the cells are
working files a repository need not keep) resumes from it: its entries become the cells again.
"""
from __future__ import annotations

import json
import math
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .result import GaitResult, read_meta, write_npz
from .terrain import Flat, Ramp, Stairs, as_terrain, terrain_from_repr
from .validation import check_number

#: IPOPT options of a continuation solve over the build's (its guess is a solved neighbour).
#: Empty: IPOPT's defaults. A small initial barrier and bound push, which re-solves the same
#: problem from its own optimum quickly, stalls when the speed has changed
#: (benchmarks/README.md, "The gait library")
CONTINUATION_IPOPT: dict = {}
#: the library file's format; another is refused
LIBRARY_FORMAT = 1


# ------------------------------------------------------------------ the grid and its order
def terrain_coordinate(terrain) -> tuple:
    """``(kind, value)`` of a terrain on the library's axes: ramps and flat ground on
    ``("slope", angle)``, stairs on ``("stairs w=W", rise)``, anything else on its repr."""
    t = as_terrain(terrain)
    if isinstance(t, Stairs):
        return (f"stairs w={float(t.step_run):g}", float(t.step_height))
    if isinstance(t, (Ramp, Flat)):
        return ("slope", float(t.angle))
    return (repr(t), 0.0)


def continuation_plan(n_terrains: int, n_speeds: int, root: tuple) -> list:
    """The cells of an ``n_terrains x n_speeds`` grid in waves of equal grid (Manhattan)
    distance from ``root``: a list of waves, each a list of ``(cell, parents)`` with ``parents``
    the neighbours one step nearer the root, in order of preference (the speed neighbour on the
    same terrain first, then the terrain neighbour at the same speed). The root's parents are
    empty."""
    ri, rj = root
    if not (0 <= ri < n_terrains and 0 <= rj < n_speeds):
        raise ValueError(f"root: {root!r} is outside the {n_terrains} x {n_speeds} grid")
    waves = {}
    for i in range(n_terrains):
        for j in range(n_speeds):
            k = abs(i - ri) + abs(j - rj)
            parents = []
            if j != rj:
                parents.append((i, j - int(np.sign(j - rj))))
            if i != ri:
                parents.append((i - int(np.sign(i - ri)), j))
            waves.setdefault(k, []).append(((i, j), parents))
    return [waves[k] for k in sorted(waves)]


def root_cell(terrains, speeds) -> tuple:
    """The cell a build starts from: the terrain nearest flat ground (by the slope or rise of
    :func:`terrain_coordinate`), the middle speed."""
    i = int(np.argmin([abs(terrain_coordinate(t)[1]) for t in terrains]))
    return i, (len(speeds) - 1) // 2


# ------------------------------------------------------------------ entries and the library
@dataclass
class LibraryEntry:
    """One cell: its terrain and speed, how it was solved (``attempts``: one dict per solve with
    ``start`` ("random seed k" or "continuation from <terrain> at <v> m/s"), ``status``,
    ``iterations``, ``solve_time``, ``verified``), and the chosen gait's figures (``status``,
    ``verified``, ``cot_motion``, ``walks``, ``sim_steps``, ``sim_cot``); ``gait`` is None when
    no attempt converged."""

    terrain: str
    speed: float
    status: str
    success: bool
    verified: bool | None
    cot_motion: float
    iterations: int
    solve_time: float
    start: str
    attempts: list = field(default_factory=list)
    walks: bool | None = None
    sim_steps: int | None = None
    sim_cot: float | None = None
    error: str | None = None
    gait: GaitResult | None = field(default=None, repr=False)

    @property
    def usable(self) -> bool:
        """Converged and verified (walking is reported, not required)."""
        return bool(self.success and self.verified and self.gait is not None)

    def record(self) -> dict:
        """The entry without its gait, as JSON fields."""
        return {k: getattr(self, k) for k in ("terrain", "speed", "status", "success", "verified", "cot_motion",
                                              "iterations", "solve_time", "start", "attempts", "walks", "sim_steps",
                                              "sim_cot", "error")}


@dataclass
class LibraryReference:
    """A blend of library gaits for a controller: ``phase`` (K,) in [0, 1) over the step, the
    state ``q, v`` and torques ``u`` (K, .) on it, the blended ``durations`` of the domains,
    ``step_time``, ``speed``, and the entries blended with their ``weights``. Within each
    domain the phase is the domain's own normalised time, so domains of different duration
    blend sample by sample."""

    phase: np.ndarray
    q: np.ndarray
    v: np.ndarray
    u: np.ndarray
    domain: np.ndarray
    durations: np.ndarray
    step_time: float
    speed: float
    sources: list
    weights: list

    @property
    def t(self) -> np.ndarray:
        """Time of every sample (s), from the blended durations."""
        starts = np.r_[0.0, np.cumsum(self.durations)[:-1]]
        n = len(self.durations)
        local = (self.phase * n) - self.domain
        return starts[self.domain] + local * self.durations[self.domain]


class GaitLibrary:
    """Gaits over a grid of terrains and speeds (:func:`build_library`); ``entries`` in grid
    order, ``terrains`` (reprs) and ``speeds`` its axes, ``params`` how it was built."""

    def __init__(self, terrains, speeds, entries, params=None):
        self.terrains = [repr(as_terrain(t)) if not isinstance(t, str) else t for t in terrains]
        self.speeds = [float(v) for v in speeds]
        self.entries = list(entries)
        self.params = dict(params or {})

    def __len__(self):
        return len(self.entries)

    def entry(self, terrain, speed) -> LibraryEntry:
        """The entry of a grid cell (exact terrain and speed), or KeyError."""
        key = (repr(as_terrain(terrain)) if not isinstance(terrain, str) else terrain, float(speed))
        for e in self.entries:
            if (e.terrain, e.speed) == key:
                return e
        raise KeyError(f"no entry for {key[0]} at {key[1]:g} m/s")

    def usable(self) -> list:
        return [e for e in self.entries if e.usable]

    # ----------------------------------------------------------------- lookups
    def _axes_scale(self):
        vals = sorted({terrain_coordinate(terrain_from_repr(t))[1] for t in self.terrains})
        dt = min(np.diff(vals)) if len(vals) > 1 else 1.0
        dv = min(np.diff(sorted(set(self.speeds)))) if len(set(self.speeds)) > 1 else 1.0
        return float(dt) or 1.0, float(dv) or 1.0

    def nearest(self, terrain, speed: float) -> LibraryEntry:
        """The usable entry nearest ``(terrain, speed)``: of the same terrain kind if there is one
        (:func:`terrain_coordinate`), at the least distance in grid steps (each axis divided by
        its smallest spacing)."""
        check_number("speed", speed, lo=0, lo_open=True, unit="m/s", what="a speed")
        kind, val = terrain_coordinate(terrain)
        cands = self.usable()
        if not cands:
            raise ValueError("library: no usable (converged and verified) entry")
        same = [e for e in cands if terrain_coordinate(terrain_from_repr(e.terrain))[0] == kind]
        pool = same or cands
        st, sv = self._axes_scale()

        def dist(e):
            v2 = terrain_coordinate(terrain_from_repr(e.terrain))[1]
            return math.hypot((v2 - val) / st, (e.speed - float(speed)) / sv)
        return min(pool, key=dist)

    def interpolate(self, terrain, speed: float, samples_per_domain: int = 50) -> LibraryReference:
        """A blend of the usable entries around ``(terrain, speed)``: bilinear over the grid cell
        that brackets it (the terrain's value on its kind's axis, and the speed) when its four
        corners (two on an axis of one value) are usable, else the nearest entry alone. Each gait
        is sampled at ``samples_per_domain`` points of every domain's normalised time (its node
        values linearly interpolated); q, v, u and the durations are blended with the weights."""
        check_number("speed", speed, lo=0, lo_open=True, unit="m/s", what="a speed")
        check_number("samples_per_domain", samples_per_domain, lo=2, integer=True)
        kind, val = terrain_coordinate(terrain)
        by_kind = {}
        for t in self.terrains:
            k2, v2 = terrain_coordinate(terrain_from_repr(t))
            if k2 == kind:
                by_kind[v2] = t
        corners = None
        if by_kind:
            tv = sorted(by_kind)
            sv = sorted(set(self.speeds))
            ta, tb, wt = _bracket(tv, val)
            sa, sb, ws = _bracket(sv, float(speed))
            if ta is not None and sa is not None:
                cells = [((ta, sa), (1 - wt) * (1 - ws)), ((tb, sa), wt * (1 - ws)),
                         ((ta, sb), (1 - wt) * ws), ((tb, sb), wt * ws)]
                merged = {}
                for (a, b), w in cells:
                    merged[(a, b)] = merged.get((a, b), 0.0) + w
                try:
                    ents = [(self.entry(by_kind[a], b), w) for (a, b), w in merged.items() if w > 0]
                except KeyError:            # a corner not built
                    ents = []
                if ents and all(e.usable for e, _ in ents):
                    corners = ents
        if corners is None:
            corners = [(self.nearest(terrain, speed), 1.0)]
        return _blend(corners, samples_per_domain)

    def course(self, spec, speed: float) -> list:
        """The sections of a course (:func:`amber_opt.sim.course.plan_course`) from
        ``spec``, a list of ``(terrain, steps)``: for each, the usable entry of exactly that
        terrain nearest ``speed`` (a course's ground is laid out of its gaits' terrains, so a
        neighbouring terrain will not do); returns ``[(name, gait, steps)]``."""
        check_number("speed", speed, lo=0, lo_open=True, unit="m/s", what="a speed")
        out = []
        for k, item in enumerate(spec):
            try:
                terrain, steps = item
            except (TypeError, ValueError):
                raise ValueError(f"spec: item {k} should be (terrain, steps), got {item!r}") from None
            key = repr(as_terrain(terrain))
            cands = [e for e in self.usable() if e.terrain == key]
            if not cands:
                raise ValueError(f"spec: the library has no usable entry on {key} (item {k}; "
                                 f"its terrains: {', '.join(self.terrains)})")
            e = min(cands, key=lambda e: abs(e.speed - float(speed)))
            out.append((f"{key} at {e.speed:g} m/s", e.gait, steps))
        return out

    # ----------------------------------------------------------------- persistence
    def save(self, path) -> Path:
        """Write the library to one ``.npz`` (atomically): the build's parameters and every
        entry's record in a JSON header, each entry's gait as its header and arrays."""
        path = Path(path)
        if path.suffix != ".npz":
            raise ValueError(f"path: a library file ends in .npz, got {str(path)!r}")
        arrays = {}
        recs = []
        for k, e in enumerate(self.entries):
            rec = e.record()
            if e.gait is not None:
                rec["gait_header"] = e.gait.header()
                for name, a in e.gait.arrays().items():
                    arrays[f"e{k}_{name}"] = a
            recs.append(rec)
        meta = dict(library_format=LIBRARY_FORMAT, terrains=self.terrains, speeds=self.speeds, params=self.params,
                    entries=recs)
        return write_npz(path, meta, arrays)

    @classmethod
    def load(cls, path) -> "GaitLibrary":
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"path: no such library file {str(path)!r}")
        try:
            with np.load(path, allow_pickle=False) as z:
                meta = read_meta(z)
                arrays = {k: z[k] for k in z.files if k != "meta"}
        except Exception as e:
            raise ValueError(f"path: {str(path)!r} is not a gait library ({type(e).__name__}: {e})") from None
        if not isinstance(meta, dict) or meta.get("library_format") != LIBRARY_FORMAT:
            raise ValueError(f"path: {str(path)!r} is not a gait library of format {LIBRARY_FORMAT}")
        entries = []
        for k, rec in enumerate(meta["entries"]):
            rec = dict(rec)
            header = rec.pop("gait_header", None)
            gait = None
            if header is not None:
                prefix = f"e{k}_"
                parts = {n[len(prefix):]: a for n, a in arrays.items() if n.startswith(prefix)}
                gait = GaitResult.from_parts(header, parts, f"library {str(path)!r} entry {k}")
            entries.append(LibraryEntry(**rec, gait=gait))
        return cls(meta["terrains"], meta["speeds"], entries, meta.get("params"))

    def table(self) -> str:
        """One line per entry: terrain, speed, status, verified, walks, COT of the motion, start."""
        lines = [f"{'terrain':<34} {'speed':>6} {'status':<28} {'verified':<8} {'walks':<6} "
                 f"{'COT motion':>10} {'iterations':>10}  start"]
        for e in self.entries:
            cot = f"{e.cot_motion:.4f}" if e.cot_motion == e.cot_motion else "-"
            lines.append(f"{e.terrain:<34} {e.speed:6.3f} {e.status:<28} {str(e.verified):<8} {str(e.walks):<6} "
                         f"{cot:>10} {e.iterations:>10}  {e.start}")
        return "\n".join(lines)


def _bracket(values, x):
    """``(a, b, w)`` with a <= x <= b adjacent in ``values`` and w the weight of b; ``(a, a, 0)``
    on a single value equal to x; ``(None, None, None)`` outside."""
    if len(values) == 1:
        return (values[0], values[0], 0.0) if math.isclose(values[0], x, abs_tol=1e-9) else (None, None, None)
    if x < values[0] - 1e-9 or x > values[-1] + 1e-9:
        return None, None, None
    j = int(np.clip(np.searchsorted(values, x), 1, len(values) - 1))
    a, b = values[j - 1], values[j]
    w = float(np.clip((x - a) / (b - a), 0.0, 1.0))
    return a, b, w


def _sample(gait: GaitResult, K: int):
    """q, v, u of a gait at K points of every domain's normalised time (node values linearly
    interpolated), with the domain index of each sample."""
    doms = np.unique(gait.domain)
    Q, V, U, D = [], [], [], []
    for n, d in enumerate(doms):
        m = gait.domain == d
        t = gait.t[m]
        s = (t - t[0]) / max(t[-1] - t[0], 1e-12)
        grid = np.arange(K) / K
        Q.append(np.stack([np.interp(grid, s, c) for c in gait.q[m].T], 1))
        V.append(np.stack([np.interp(grid, s, c) for c in gait.v[m].T], 1))
        U.append(np.stack([np.interp(grid, s, c) for c in gait.u[m].T], 1))
        D.append(np.full(K, n))
    return np.vstack(Q), np.vstack(V), np.vstack(U), np.concatenate(D)


def _blend(corners, K: int) -> LibraryReference:
    total = sum(w for _, w in corners)
    parts = [(e, w / total) for e, w in corners]
    q = v = u = 0.0
    dur = 0.0
    dom = None
    ndom = None
    for e, w in parts:
        Q, V, U, D = _sample(e.gait, K)
        if ndom is None:
            ndom, dom = len(e.gait.durations), D
        elif len(e.gait.durations) != ndom:
            raise ValueError("library: entries with different contact sequences cannot be blended")
        q, v, u = q + w * Q, v + w * V, u + w * U
        dur = dur + w * np.asarray(e.gait.durations, float)
    phase = (dom + np.tile(np.arange(K) / K, ndom)) / ndom
    step_time = float(np.sum(dur))
    speed = float(sum(w * e.gait.speed for e, w in parts))
    return LibraryReference(phase=phase, q=q, v=v, u=u, domain=dom, durations=np.asarray(dur), step_time=step_time,
                            speed=speed, sources=[(e.terrain, e.speed) for e, _ in parts],
                            weights=[float(w) for _, w in parts])


# ------------------------------------------------------------------ building
def _cell_path(store: Path, k: int) -> Path:
    return store / "cells" / f"cell_{k:04d}.npz"


def solve_task(params: dict, i: int):
    """One task of a build, in its worker: a cell solved by continuation from its parent's gait
    file (random restarts after it, where it fails), or from one random guess. A random start
    solves the free-speed NLP first and then the cell's speed from that gait: from a random guess
    the speed row alone rarely converges (benchmarks/README.md, "The gait library"). The best
    verified gait is walked. ``(i, (attempts, GaitResult or None,
    walk fields), None)`` or ``(i, None, traceback)``."""
    from .solve import solve_gait
    from .verify import verify
    try:
        task = params["tasks"][str(i)]
        terrain = terrain_from_repr(task["terrain"])
        speed = float(task["speed"])
        settings = dict(params["settings"])
        at_speed = dict(settings, speed=speed, speed_tol=params["speed_tol"])
        nodes = tuple(params["nodes"])
        cont = dict(CONTINUATION_IPOPT, **params["ipopt_options"])
        attempts, best = [], None

        def attempt(start, kw, stage_settings):
            nonlocal best
            g = solve_gait(terrain, nodes=nodes, **kw, **stage_settings)
            final = "speed" in stage_settings
            rep = verify(g) if (g.success and final) else None
            ok = None if rep is None else bool(rep.ok)
            attempts.append(dict(start=start, status=g.status, iterations=int(g.iterations),
                                 solve_time=float(g.solve_time), verified=ok,
                                 verify_failed=[] if rep is None else [c.name for c in rep.checks if not c.passed],
                                 cot_motion=float(g.cot_variants.get("motion", math.nan)) if g.success else math.nan))
            if ok and (best is None or g.cot_variants["motion"] < best[0].cot_variants["motion"]):
                best = (g, start)
            return g

        def from_random(seed):
            free = attempt(f"random seed {seed}, speed free", dict(seed=seed, ipopt_options=dict(params["ipopt_options"])),
                           settings)
            if free.success:
                attempt(f"random seed {seed}, then {speed:g} m/s", dict(initial_guess=free, ipopt_options=cont), at_speed)

        parent = task.get("parent")
        if parent is not None:
            attempt(f"continuation from {parent['terrain']} at {parent['speed']:g} m/s",
                    dict(initial_guess=GaitResult.load(parent["file"]), ipopt_options=cont), at_speed)
            if best is None:
                for seed in range(int(params["restarts"])):
                    from_random(seed)
        for seed in task.get("seeds", []):
            from_random(seed)
        walk = dict(walks=None, sim_steps=None, sim_cot=None)
        if best is not None and params["walk_steps"]:
            from .sim.validate import walk_test
            w = walk_test(best[0], steps=int(params["walk_steps"]))
            walk = dict(walks=bool(w.walks), sim_steps=int(w.steps), sim_cot=float(w.cot_sim))
        return i, (attempts, best, walk), None
    except Exception:
        return i, None, traceback.format_exc()


def _cell_record(terrain: str, speed: float, results: list) -> tuple:
    """A cell's record and gait from its tasks' results ``(attempts, best, walk)``: the cheapest
    verified gait of all (by COT of the motion), every attempt listed."""
    attempts = [a for r in results for a in r[0]]
    done = [(r[1], r[2]) for r in results if r[1] is not None]
    errors = [a["error"] for a in attempts if a.get("error")]
    rec = dict(terrain=terrain, speed=speed, attempts=attempts, iterations=sum(a["iterations"] for a in attempts),
               solve_time=sum(a["solve_time"] for a in attempts), error=errors[0] if errors else None)
    if not done:
        last = attempts[-1] if attempts else {}
        unverified = any(a.get("verified") is False for a in attempts)   # converged, failed verify
        rec.update(status="Not_Verified" if unverified else last.get("status", "no attempt"), success=False,
                   verified=False if unverified else None, cot_motion=math.nan, start="", walks=None, sim_steps=None,
                   sim_cot=None)
        return rec, None
    (g, start), walk = min(done, key=lambda d: d[0][0].cot_variants["motion"])
    rec.update(status=g.status, success=True, verified=True, cot_motion=float(g.cot_variants["motion"]), start=start,
               **walk)
    return rec, g


def _identity(terrains, speeds, nodes, settings, ipopt_options, restarts, speed_tol, walk_steps) -> dict:
    from ._version import __version__
    from .nlp.problem import check_nodes
    from .nlp.settings import Settings
    check_nodes(nodes, 4)
    for t in terrains:  # bad settings fail here, naming the field
        Settings.from_kwargs(**settings, speed=float(speeds[0]), speed_tol=speed_tol).for_terrain(t)
    return dict(library_format=LIBRARY_FORMAT, terrains=[repr(t) for t in terrains], speeds=[float(v) for v in speeds],
                nodes=[int(k) for k in nodes], settings=json.loads(json.dumps(settings)),
                ipopt_options=json.loads(json.dumps(ipopt_options)), restarts=int(restarts),
                speed_tol=float(speed_tol), walk_steps=int(walk_steps), continuation_ipopt=dict(CONTINUATION_IPOPT),
                made_by=__version__)


def build_library(terrains, speeds, store, nodes=(21, 21, 21, 5), restarts: int = 3, speed_tol: float = 0.0,
                  walk_steps: int = 20, workers: int | None = None, executor=None, progress: bool = True,
                  ipopt_options: dict | None = None, continuation: bool = True, run=None, **settings) -> GaitLibrary:
    """Solve a grid of terrains x speeds by continuation (module docstring); resumable in
    ``store``; returns the :class:`GaitLibrary` (also written to ``store/library.npz``).

    Parameters
    ----------
    terrains : list of Terrain
        In grid order (neighbours adjacent).
    speeds : list of float
        m/s; sorted here.
    store : path
        Directory of the build (created).
    restarts : int, default 3
        Random guesses for the root, and for a cell whose continuation fails.
    speed_tol : float, default 0
        Band of the speed row (m/s; 0: the speed exactly).
    walk_steps : int, default 20
        Steps walked in MuJoCo per usable entry (0: none; needs the ``[sim]`` extra).
    continuation : bool, default True
        False: every cell from ``restarts`` random guesses alone (the baseline continuation is
        measured against).
    workers, executor :
        As for :func:`amber_opt.sweep`: local processes, or any ``concurrent.futures.Executor``.
    run : callable, optional
        The function solving one task (default :func:`solve_task`; tests inject others).
    **settings
        NLP settings for every cell (``speed`` and ``speed_tol`` are the build's).
    """
    from .experiments.executor import run_indices
    from .ipopt import check_ipopt_options
    terrains = [as_terrain(t) for t in terrains]
    if not terrains:
        raise ValueError("terrains: expected at least one terrain")
    try:
        speeds = sorted(float(v) for v in speeds)
    except (TypeError, ValueError):
        raise ValueError(f"speeds: expected speeds in m/s, got {speeds!r}") from None
    if not speeds:
        raise ValueError("speeds: expected at least one speed")
    for v in speeds:
        check_number("speeds", v, lo=0, lo_open=True, unit="m/s", what="a speed")
    if len(set(speeds)) != len(speeds):
        raise ValueError(f"speeds: expected distinct speeds, got {speeds!r}")
    if len({repr(t) for t in terrains}) != len(terrains):
        raise ValueError(f"terrains: expected distinct terrains, got {[repr(t) for t in terrains]!r}")
    for name in ("speed", "speed_tol"):
        if name in settings:
            raise ValueError(f"{name}: set by the build (speeds=, speed_tol=), not as a setting")
    check_number("restarts", restarts, lo=1, integer=True)
    check_number("speed_tol", speed_tol, lo=0, unit="m/s", what="a speed band")
    check_number("walk_steps", walk_steps, lo=0, integer=True)
    if not isinstance(continuation, bool):
        raise ValueError(f"continuation: expected True or False, got {continuation!r}")
    ipopt_options = check_ipopt_options(ipopt_options)
    params = _identity(terrains, speeds, nodes, settings, ipopt_options, restarts, speed_tol, walk_steps)
    params["continuation"] = continuation
    store = Path(store)
    store.mkdir(parents=True, exist_ok=True)
    (store / "cells").mkdir(exist_ok=True)
    man = store / "build.json"
    if not man.exists() and (store / "library.npz").exists():
        _restore_cells(store, params)
    if man.exists():
        have = json.loads(man.read_text())
        diff = [k for k in params if k != "made_by" and have.get(k) != params[k]]
        if diff:
            raise ValueError(f"store: {str(store)!r} holds a build with other {', '.join(diff)}; use another store")
    else:
        man.write_text(json.dumps(params, indent=1))
    nt, ns = len(terrains), len(speeds)
    index = {(i, j): i * ns + j for i in range(nt) for j in range(ns)}
    done = {}
    for k in index.values():
        p = _cell_path(store, k)
        if p.exists():
            with np.load(p, allow_pickle=False) as z:
                done[k] = read_meta(z)["library_record"]
    bar = _bar(nt * ns, len(done)) if progress else None
    t0 = time.time()
    lib = None
    for wave in continuation_plan(nt, ns, root_cell(terrains, speeds)):
        tasks, cell_of, pending, results = {}, {}, {}, {}
        for (i, j), parents in wave:
            k = index[(i, j)]
            if k in done:
                continue
            base = dict(terrain=repr(terrains[i]), speed=speeds[j])
            parent = None
            for pi, pj in (parents if continuation else []):
                pk = index[(pi, pj)]
                if done.get(pk, {}).get("verified"):
                    parent = dict(file=str(_cell_path(store, pk)), terrain=repr(terrains[pi]), speed=speeds[pj])
                    break
            # a cell with a parent is one task; one without, a task per random seed (in parallel)
            subtasks = ([dict(base, parent=parent)] if parent is not None
                        else [dict(base, parent=None, seeds=[seed]) for seed in range(restarts)])
            for t in subtasks:
                tid = len(tasks)
                tasks[str(tid)] = t
                cell_of[tid] = k
            pending[k], results[k] = len(subtasks), []
        if not tasks:
            continue
        wave_params = dict(params, tasks=tasks)

        def finish(tid, out, err, status=None):
            k = cell_of[tid]
            t = tasks[str(tid)]
            if out is None:
                out = ([dict(start="", status=status or "Python_Exception", iterations=0, solve_time=0.0, verified=None,
                             cot_motion=math.nan, error=err)], None, None)
            results[k].append(out)
            pending[k] -= 1
            if pending[k]:
                return
            rec, g = _cell_record(t["terrain"], t["speed"], results[k])
            _write_cell(store, k, rec, g)
            done[k] = rec
            if bar is not None:
                bar.update(1)
                usable = sum(bool(r.get("verified")) for r in done.values())
                bar.set_postfix_str(f"usable {usable}, {time.time() - t0:.0f} s")
        run_indices(run or solve_task, wave_params, sorted(cell_of), finish, executor=executor, workers=workers)
        lib = _assemble(store, terrains, speeds, index, params)
        lib.save(store / "library.npz")
    if bar is not None:
        bar.close()
    if lib is None:  # nothing left to solve
        lib = _assemble(store, terrains, speeds, index, params)
        lib.save(store / "library.npz")
    return lib


def _restore_cells(store: Path, params: dict):
    """A store holding only its ``library.npz`` (the one file a repository keeps of a build) is
    resumed from it: each entry is written back as its cell and the build's parameters as
    ``build.json``, after the same identity check a ``build.json`` gets."""
    lib = GaitLibrary.load(store / "library.npz")
    diff = [k for k in params if k != "made_by" and lib.params.get(k) != params[k]]
    if diff:
        raise ValueError(f"store: {str(store)!r} holds a library built with other {', '.join(diff)}; "
                         "use another store")
    ns = len(lib.speeds)
    for e in lib.entries:
        k = lib.terrains.index(e.terrain) * ns + lib.speeds.index(e.speed)
        if not _cell_path(store, k).exists():
            _write_cell(store, k, e.record(), e.gait)
    (store / "build.json").write_text(json.dumps(lib.params, indent=1))


def _write_cell(store: Path, k: int, rec: dict, g):
    """A finished cell: its gait file with the record in the header, or the record alone."""
    path = _cell_path(store, k)
    if g is not None:
        g.save(path, extra=dict(library_record=rec))
    else:
        write_npz(path, dict(library_record=rec))


def _assemble(store: Path, terrains, speeds, index, params) -> GaitLibrary:
    """The library of every cell file in the store, in grid order (each file read once)."""
    entries = []
    for k in sorted(index.values()):
        p = _cell_path(store, k)
        if not p.exists():
            continue
        with np.load(p, allow_pickle=False) as z:
            meta = read_meta(z)
            arrays = {n: z[n] for n in z.files if n != "meta"}
        gait = GaitResult.from_parts(meta, arrays, f"library cell {str(p)!r}") if "q" in arrays else None
        entries.append(LibraryEntry(**meta["library_record"], gait=gait))
    return GaitLibrary(terrains, speeds, entries, params)


def _bar(n, initial):
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return None
    return tqdm(total=n, initial=initial, desc="library", unit="cell", dynamic_ncols=True)
