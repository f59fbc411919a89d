"""GaitResult: one solve's status, figures and trajectories, with the hybrid
system it was solved for (robot spec and contact sequence), and its file format
(.npz: arrays plus a JSON header)."""
from __future__ import annotations

import dataclasses
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .terrain import Terrain, terrain_from_repr


def meta_array(meta: dict) -> np.ndarray:
    """A JSON header as UTF-8 bytes (uint8), the form gait and sweep files store."""
    return np.frombuffer(json.dumps(meta, default=_json_default).encode("utf-8"), dtype=np.uint8)


def write_npz(path, meta: dict, arrays: dict | None = None) -> Path:
    """Write ``path`` (.npz) atomically: the JSON header ``meta`` and ``arrays``, through a
    temporary file replaced in one step, so a reader never sees a torn file."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, meta=meta_array(meta), **(arrays or {}))   # the JSON header shrinks 3x
    tmp.replace(path)
    return path


def read_meta(z) -> dict:
    """The JSON header of an open .npz (UTF-8 bytes, or a numpy string in the oldest files)."""
    m = z["meta"]
    return json.loads(m.tobytes().decode("utf-8") if m.dtype == np.uint8 else str(m))


@dataclass
class GaitResult:
    """One solve: status, figures, trajectories (at every node, domain by domain).

    ``sequence`` (:meth:`ContactSequence.to_dict`) and ``robot_spec``
    (:attr:`RobotModel.spec`) record the hybrid system; :meth:`contact_sequence`
    and :meth:`robot` rebuild it (files written before they were recorded:
    the paper's sequence and AMBER 3 at ``total_mass``).
    """

    success: bool
    status: str
    status_code: int
    iterations: int
    solve_time: float
    max_violation: float
    cot: float
    step_time: float
    step_length: float
    speed: float
    dt: np.ndarray
    seed: int | None
    terrain: Terrain
    nodes: tuple
    total_mass: float
    x: np.ndarray
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    u: np.ndarray
    contact_forces: np.ndarray
    domain: np.ndarray
    settings: dict = field(default_factory=dict)
    cot_objective: float = float("nan")
    ipopt_options: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)
    error: str | None = None
    durations: np.ndarray | None = None
    sequence: dict | None = None
    robot_spec: dict | None = None
    #: IPOPT's multipliers at the solution, of the rows IPOPT saw (``mult_g``) and of the variables'
    #: lower and upper bounds: a warm start of the same NLP (or one of the same size) starts from
    #: them (:func:`amber_opt.solve.solve_gait`); None in files written before they were kept
    mult_g: np.ndarray | None = None
    mult_x_L: np.ndarray | None = None
    mult_x_U: np.ndarray | None = None

    # ----------------------------------------------------------- persistence
    _ARRAYS = ("dt", "x", "t", "q", "v", "a", "u", "contact_forces", "domain", "durations", "mult_g", "mult_x_L",
               "mult_x_U")

    def save(self, path, extra: dict | None = None, trajectories: bool = True) -> Path:
        """Write ``path`` (.npz) atomically: arrays plus a JSON header with everything else.

        ``extra``: more JSON header entries (a sweep's record and parameters);
        ``trajectories=False`` keeps the figures only (failed sweep runs)."""
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(path.suffix + ".npz") if path.suffix else path.with_suffix(".npz")
        meta = dict(extra or {})
        meta.update(self.header())
        arrays = self.arrays() if trajectories else {}
        if not path.parent.is_dir():
            raise FileNotFoundError(f"path: directory {str(path.parent)!r} does not exist (saving {str(path)!r})")
        return write_npz(path, meta, arrays)

    @classmethod
    def load(cls, path) -> "GaitResult":
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"path: no such gait file {str(path)!r}")
        if path.is_dir():
            raise ValueError(f"path: {str(path)!r} is a directory, expected a gait file (.npz)")
        not_ours = f"path: {str(path)!r} is not a gait file written by amber_opt"
        try:
            with np.load(path, allow_pickle=False) as z:
                if not hasattr(z, "files") or "meta" not in z.files:
                    raise ValueError(not_ours + " (no gait header in it)")
                meta = read_meta(z)
                arrays = {k: z[k] for k in cls._ARRAYS if k in z}
        except ValueError as e:
            if str(e).startswith(not_ours):
                raise
            raise ValueError(not_ours + " (not an .npz archive of arrays)") from None
        except (OSError, EOFError, zipfile.BadZipFile) as e:
            raise ValueError(f"{not_ours} ({type(e).__name__}: {e})") from None
        return cls.from_parts(meta, arrays, f"path: {str(path)!r}")

    @classmethod
    def from_parts(cls, meta: dict, arrays: dict, where: str = "gait") -> "GaitResult":
        """A gait from the JSON header and the arrays :meth:`save` writes (a gait file, or one entry
        of a gait library); ``where`` names the source in errors."""
        if not isinstance(meta, dict) or "terrain" not in meta or "nodes" not in meta:
            raise ValueError(f"{where} is not a gait file written by amber_opt (its header lacks the terrain and nodes)")
        names = {f.name for f in dataclasses.fields(cls)}
        if "q" not in arrays:
            raise ValueError(f"{where} holds no trajectories (a sweep keeps them for converged "
                             f"runs only; status {meta.get('status')!r})")
        meta = {k: v for k, v in meta.items() if k in names}  # sweep files carry more
        meta["terrain"] = terrain_from_repr(meta["terrain"])
        meta["nodes"] = tuple(meta["nodes"])
        return cls(**meta, **{k: arrays[k] for k in cls._ARRAYS if k in arrays})

    def header(self) -> dict:
        """The JSON header :meth:`save` writes (everything but the arrays)."""
        meta = {k: getattr(self, k) for k in ("success", "status", "status_code", "iterations", "solve_time",
                                              "max_violation", "cot", "cot_objective", "step_time", "step_length",
                                              "speed", "seed", "total_mass", "settings", "ipopt_options", "stats",
                                              "error", "sequence", "robot_spec")}
        meta["terrain"] = repr(self.terrain)
        meta["nodes"] = list(self.nodes)
        from ._version import __version__
        meta["version"] = __version__
        return meta

    def arrays(self) -> dict:
        """The arrays :meth:`save` writes."""
        return {k: np.asarray(getattr(self, k)) for k in self._ARRAYS if getattr(self, k) is not None}

    # ------------------------------------------------------- hybrid system
    def contact_sequence(self):
        """The ContactSequence this gait was solved for, with its node counts."""
        from .hybrid import ContactSequence, heel_toe_walking
        seq = ContactSequence.from_dict(self.sequence) if self.sequence else heel_toe_walking()
        return seq.with_nodes(self.nodes)

    def robot(self):
        """The RobotModel this gait was solved for (built once, then cached)."""
        r = self.__dict__.get("_robot")
        if r is None:
            from .model import robot_from_spec
            r = self.__dict__["_robot"] = robot_from_spec(self.robot_spec, self.total_mass)
        return r

    def on_step(self, step: int, q, v=None, a=None, u=None):
        """The gait's state at step ``step`` of a walk that repeats it (Eq. 8):
        legs swapped on odd steps, x and z advanced by ``step`` step lengths
        and rises. ``q`` (nq,) or (K, nq); v, a, u optional. Returns q, or the
        tuple (q, v, a, u) when any of them is given."""
        R = self.robot().relabel
        odd = step % 2 == 1 and self.contact_sequence().relabels  # a two-step period never swaps

        def swap(y, f):
            return None if y is None else np.array(f(y) if odd else y, float)
        q = swap(q, R.q)
        q[..., 0] += step * float(self.q[-1, 0] - self.q[0, 0])
        q[..., 1] += step * float(self.q[-1, 1] - self.q[0, 1])
        if v is None and a is None and u is None:
            return q
        return q, swap(v, R.v), swap(a, R.v), swap(u, R.u)

    def motion(self, robot=None):
        """The figures of the motion between the nodes (:func:`amber_opt.motion.analyse_motion`:
        its COT, work, dynamics residual, energy balance), computed once, then cached."""
        m = self.__dict__.get("_motion")
        if m is None:
            from .motion import analyse_motion
            m = self.__dict__["_motion"] = analyse_motion(self, robot)
        return m

    @property
    def restarts(self) -> int | None:
        """How many times the solve restarted at IPOPT's iteration cap (``Settings.restarts_at_cap``;
        ``stats["restarts"]`` logs every solve); None when restarts were off."""
        log = self.stats.get("restarts")
        return None if log is None else len(log) - 1

    @property
    def cot_motion(self) -> float:
        """Eq. 11 on the motion between the nodes (:meth:`motion`), the COT the
        gait's motion costs; ``cot`` is the cost's quadrature of it."""
        return float(self.motion().cot)

    @property
    def cot_variants(self) -> dict:
        """COT in other papers' definitions (``positive_work``,
        ``with_impact_losses``) with ``impact_loss`` and ``energy`` in J, and
        ``motion``, Eq. 11 on the motion between the nodes; see
        :func:`amber_opt.solve.cot_variants`."""
        out = dict(self.stats.get("cot_variants", {}))
        if "motion" not in out and self.q is not None and len(self.q):
            out["motion"] = self.cot_motion
        return out

    def summary(self) -> str:
        dt = ", ".join(f"{d:.4g}" for d in self.dt)
        cv = self.cot_variants
        lines = [
            f"status        {self.status} ({self.status_code}){'' if self.success else '  [NOT CONVERGED]'}",
            f"terrain       {self.terrain!r}   nodes {tuple(self.nodes)}   seed {self.seed}"
            + (f"   robot {self.robot().name}" if (self.robot_spec or {}).get("loader", "amber3") != "amber3" else "")
            + (f"   passive {self.settings['passive']}" if (self.settings or {}).get("passive") else ""),
            f"COT           {self.cot:.4f}" + (f"   (of the motion {cv['motion']:.4f}; positive work only "
                                                  f"{cv['positive_work']:.4f}, with impact losses "
                                                  f"{cv['with_impact_losses']:.4f})" if "positive_work" in cv else ""),
            (f"speed         {self.speed:.3f} m/s   step length {self.step_length:.3f} m   step time {self.step_time:.3f} s"
             if self.contact_sequence().relabels else
             f"speed         {self.speed:.3f} m/s   period length {self.step_length:.3f} m   period {self.step_time:.3f} s"
             " (two steps)"),
            f"dt            [{dt}] s",
            f"durations     [{', '.join(f'{d:.3f}' for d in self.durations)}] s" if self.durations is not None else "",
            f"solve         {self.solve_time:.1f} s, {self.iterations} iterations, max violation {self.max_violation:.2e}"
            + (f" ({self.restarts} restart{'s' if self.restarts > 1 else ''} at the iteration cap)"
               if self.restarts else ""),
        ]
        return "\n".join(l for l in lines if l)

    def plot(self, kind: str = "joints", out=None, **kw):
        """A figure of this gait (``amber_opt.plots``): joints | phase | tiles | forces."""
        from .plots import plot_gait
        return plot_gait(self, kind, out=out, **kw)

    def export(self, out, rate: float = 1000.0):
        """Resampled trajectories for a controller (``amber_opt.export``), .csv or .json."""
        from .export import export
        return export(self, out, rate=rate)

    def __repr__(self):
        return (f"GaitResult(success={self.success}, status={self.status!r}, cot={self.cot:.4g}, "
                f"speed={self.speed:.3g}, step_time={self.step_time:.3g}, terrain={self.terrain!r})")


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    return repr(o)
