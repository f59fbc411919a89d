"""Resample a gait for a controller and write it as CSV or JSON.

Between adjacent nodes of a domain, ``q`` is the cubic Hermite of q with v
(C1 in time, the polynomial the collocation implies) and ``v`` its time
derivative (so v is exactly dq/dt, continuous, and equals the gait's v at
the nodes); ``u`` and the contact forces are the quadratic through
the three nodes of their Hermite-Simpson interval. At a domain boundary the
sample at the boundary time takes the later domain (post-impact values).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .hermite_simpson import hermite, hermite_rate


class NotConvergedWarning(UserWarning):
    """An exported gait did not converge."""


UNITS = {"t": "s", "domain": "-", "x": "m", "z": "m", "pitch": "rad"}


def column_names(robot, gait):
    """Names of q, v, u, forces columns (joint names from the model)."""
    qn = ["x", "z", "pitch"] + robot.joint_names
    vn = [f"d{n}" for n in qn]
    un = [f"u_{qn[i]}" for i in robot.actuated]
    fn = [f"F_{c}_{ax}" for c in robot.contact_frames for ax in ("x", "z")]
    return qn, vn, un, fn


#: highest export rate (Hz): 100 kHz is far above any controller's and keeps a step's file in memory
MAX_RATE = 1e5


def resample(gait, rate: float = 1000.0) -> dict:
    """Samples at ``rate`` Hz over one step: dict of t, domain, q, v, u, forces (arrays)."""
    if not (isinstance(rate, (int, float)) and np.isfinite(rate) and 0 < rate <= MAX_RATE):
        raise ValueError(f"rate: expected a sampling rate in Hz in (0, {MAX_RATE:g}], got {rate!r}")
    t_nodes, dom = np.asarray(gait.t), np.asarray(gait.domain)
    T = float(t_nodes[-1])
    ts = np.arange(0.0, T + 0.5 / rate, 1.0 / rate)
    ts = ts[ts <= T + 1e-12]
    nq, nu = gait.q.shape[1], gait.u.shape[1]
    F = gait.contact_forces.reshape(len(t_nodes), -1)
    Q = np.empty((len(ts), nq)); V = np.empty((len(ts), gait.v.shape[1]))
    U = np.empty((len(ts), nu)); FF = np.empty((len(ts), F.shape[1])); D = np.empty(len(ts), int)
    starts = np.r_[0, np.cumsum(gait.nodes)]
    for n in range(len(gait.nodes)):
        idx = np.arange(starts[n], starts[n + 1])
        t0, t1 = t_nodes[idx[0]], t_nodes[idx[-1]]
        last = n == len(gait.nodes) - 1
        sel = (ts >= t0) & ((ts < t1) | (last & (ts <= t1 + 1e-12)))
        if t1 <= t0 or not sel.any():  # a domain shorter than the sample period may take none
            continue
        tt = ts[sel]
        # node interval j: [t_idx[j], t_idx[j+1]]
        j = np.clip(np.searchsorted(t_nodes[idx], tt, side="right") - 1, 0, len(idx) - 2)
        out_q, out_v, out_u, out_f = [], [], [], []
        for s_i, (tk, jj) in enumerate(zip(tt, j)):
            k0, k1 = idx[jj], idx[jj + 1]
            h = t_nodes[k1] - t_nodes[k0]
            s = np.array([(tk - t_nodes[k0]) / h])
            out_q.append(hermite(gait.q[k0], gait.v[k0], gait.q[k1], gait.v[k1], h, s)[0])
            out_v.append(hermite_rate(gait.q[k0], gait.v[k0], gait.q[k1], gait.v[k1], h, s)[0])
            # quadratic through the Hermite-Simpson interval (2i, 2i+1, 2i+2) of the domain
            m = 2 * (jj // 2)
            a0, a1, a2 = idx[m], idx[m + 1], idx[m + 2]
            ta, tb, tc = t_nodes[a0], t_nodes[a1], t_nodes[a2]
            la = (tk - tb) * (tk - tc) / ((ta - tb) * (ta - tc))
            lb = (tk - ta) * (tk - tc) / ((tb - ta) * (tb - tc))
            lc = (tk - ta) * (tk - tb) / ((tc - ta) * (tc - tb))
            out_u.append(la * gait.u[a0] + lb * gait.u[a1] + lc * gait.u[a2])
            out_f.append(la * F[a0] + lb * F[a1] + lc * F[a2])
        Q[sel], V[sel], U[sel], FF[sel] = out_q, out_v, out_u, out_f
        D[sel] = int(dom[idx[0]])
    return dict(t=ts, domain=D, q=Q, v=V, u=U, forces=FF)


def export(gait, out, rate: float = 1000.0, robot=None) -> Path:
    """Write the resampled gait to ``out`` (.csv or .json); returns the path.

    A gait that did not converge is written with ``converged: False`` in the
    header and a warning (``NotConvergedWarning``): it need not satisfy its
    dynamics or contacts."""
    out = Path(out)
    if not gait.success:
        import warnings
        warnings.warn(f"exporting a gait that did not converge (status {gait.status}); it need not satisfy "
                      "its dynamics or contacts", NotConvergedWarning, stacklevel=2)
    if out.suffix.lower() not in (".csv", ".json"):
        raise ValueError(f"out: expected a .csv or .json file name, got {str(out)!r}")
    robot = robot if robot is not None else gait.robot()
    S = resample(gait, rate)
    qn, vn, un, fn = column_names(robot, gait)
    cols = ["t", "domain"] + qn + vn + un + fn
    units = ([UNITS["t"], "-"] + [UNITS.get(n, "rad") for n in qn]
             + [("m/s" if n in ("dx", "dz") else "rad/s") for n in vn] + ["N m"] * len(un) + ["N"] * len(fn))
    data = np.column_stack([S["t"], S["domain"], S["q"], S["v"], S["u"], S["forces"]])
    meta = dict(source="amber_opt gait export", terrain=repr(gait.terrain), rate_hz=float(rate),
                step_time=float(gait.step_time), cot=float(gait.cot), status=gait.status,
                converged=bool(gait.success),
                interpolation="q: cubic Hermite of q with v; v: its time derivative; u, forces: quadratic "
                              "over each Hermite-Simpson interval; forces in the world frame",
                one_step="the next step repeats this one with the legs swapped and x advanced by the step length")
    if out.suffix.lower() == ".csv":
        lines = [f"# {k}: {v}" for k, v in meta.items()]
        lines.append("# units: " + ", ".join(f"{c} [{u}]" for c, u in zip(cols, units)))
        np.savetxt(out, data, delimiter=",", header="\n".join(lines) + "\n" + ",".join(cols), comments="",
                   fmt="%.9g")
    else:
        out.write_text(json.dumps(dict(meta=meta, columns=cols, units=units,
                                       data={c: data[:, i].tolist() for i, c in enumerate(cols)})))
    return out
