"""A sweep's store: a directory of one file per run, written atomically, and ``sweep.json``,
the store's identity (what its runs are determined by). A store made with another identity is
refused, naming what differs; a release that leaves the NLP as it was resumes a store."""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ..result import read_meta, write_npz

#: the store's format (sweep.json and run files); a store of another format is refused
STORE_FORMAT = 1


class StoreMismatch(ValueError):
    """The store holds runs made with other parameters."""


def run_path(store: Path, i: int) -> Path:
    return Path(store) / f"run_{i:06d}.npz"


def store_identity(terrain, seed, nodes, guess, settings, ipopt_options, robot=None) -> dict:
    """What a store's runs are determined by (its identity, ``sweep.json``): the terrain, base seed,
    nodes, guess kind, the NLP settings resolved for the terrain (every default written out),
    the IPOPT options over the defaults, the robot, and the store format. The package version is
    recorded (``made_by``) but not compared: a release that leaves the NLP as it was resumes a
    store; one that changes it is refused, naming what changed."""
    from .._version import __version__
    from ..nlp.problem import check_nodes
    from ..nlp.settings import Settings
    from ..ipopt import DEFAULT_IPOPT
    own = dict(getattr(robot, "settings", None) or {})   # the robot's own settings, under the caller's
    resolved = Settings.from_kwargs(**{**own, **settings}).for_terrain(terrain)  # bad settings fail here
    check_nodes(nodes, 4)
    ipopt = dict(DEFAULT_IPOPT)
    ipopt.update(ipopt_options)
    out = dict(store_format=STORE_FORMAT, terrain=repr(terrain), seed=int(seed), nodes=[int(k) for k in nodes],
               guess=str(guess), settings=json.loads(json.dumps(settings)), nlp=json.loads(json.dumps(resolved.as_dict())),
               ipopt_options=json.loads(json.dumps(ipopt)), made_by=__version__)
    if robot is not None:  # the default robot (AMBER 3, 33.4 kg) is left out
        from ..model import RobotModel
        if not isinstance(robot, RobotModel):
            raise TypeError(f"robot: expected a RobotModel, got {type(robot).__name__}")
        if not robot.spec:
            raise ValueError("robot: a RobotModel without a spec cannot be rebuilt in the workers")
        out["robot"] = json.loads(json.dumps(robot.spec))
    return out


#: recorded in sweep.json but not part of a store's identity
_NOT_IDENTITY = ("made_by", "settings")


def _differences(have: dict, want: dict, prefix="") -> list:
    """``name: stored X, asked Y`` for every entry that differs (nested dicts by their keys)."""
    out = []
    for k in list(want) + [k for k in have if k not in want]:
        a, b = have.get(k), want.get(k)
        if isinstance(a, dict) and isinstance(b, dict):
            out += _differences(a, b, f"{prefix}{k}.")
        elif a != b:
            out.append(f"{prefix}{k}: stored {a!r}, asked {b!r}")
    return out


def _added_at_default(have: dict, params: dict):
    """A setting added to the NLP after a store was made is absent from its ``nlp``; asked at its
    default (which leaves the NLP as it was) it is no difference, so it is filled in here."""
    from ..nlp.settings import fill_added_defaults
    if isinstance(have.get("nlp"), dict):
        fill_added_defaults(have["nlp"], params.get("nlp", {}))


def load_records(store: Path, params: dict) -> dict:
    """Records already in the store, after checking its identity (:func:`store_identity`)."""
    man = store / "sweep.json"
    if man.exists():
        have = json.loads(man.read_text())
        if have.get("store_format") != params["store_format"]:
            raise StoreMismatch(f"store: {str(store)!r} is of store format {have.get('store_format', 0)!r} "
                                f"(made by amber_opt {have.get('made_by', have.get('version', '?'))}), this "
                                f"version reads format {params['store_format']}; use another store")
        _added_at_default(have, params)
        diff = _differences({k: v for k, v in have.items() if k not in _NOT_IDENTITY},
                            {k: v for k, v in params.items() if k not in _NOT_IDENTITY})
        if diff:
            raise StoreMismatch(f"store: {str(store)!r} holds runs of another NLP or study ("
                                + "; ".join(diff[:5]) + ("; ..." if len(diff) > 5 else "") + "); use another store")
    elif any(store.glob("run_*.npz")):
        raise StoreMismatch(f"store: {str(store)!r} holds run files but no sweep.json; use another store")
    else:
        store.mkdir(parents=True, exist_ok=True)
        tmp = man.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(params, indent=1))
        os.replace(tmp, man)
    out = {}
    for p in sorted(store.glob("run_*.npz")):
        try:
            with np.load(p, allow_pickle=False) as z:
                meta = read_meta(z)
        except Exception:  # a torn file cannot exist (atomic writes), but a foreign one may
            continue
        rec = meta.get("sweep_record")
        if rec is not None:
            out[int(rec["index"])] = rec
    return out


def write_run(store: Path, rec: dict, g, params: dict, keep_trajectories: bool = True):
    """One run file, atomically: the GaitResult format plus the sweep record
    (trajectories for converged runs only)."""
    path = run_path(store, rec["index"])
    extra = dict(sweep_record=rec, sweep_params=params)
    if g is not None:
        g.save(path, extra=extra, trajectories=g.success and keep_trajectories)
        return
    write_npz(path, extra)
