"""Export (resampling from the collocation polynomials) and figures."""
import json

import numpy as np
import pytest

from amber_opt import plots
from amber_opt.export import export, resample


def test_resampled_q_matches_the_nodes(gait):
    # sample exactly at the node times: a rate whose period divides the first interval
    S = resample(gait, rate=2000.0)
    for k in range(0, len(gait.t) - 1):
        if gait.t[k + 1] <= gait.t[k]:
            continue  # boundary node pair (impact): the later domain takes the sample
        i = int(np.argmin(np.abs(S["t"] - gait.t[k])))
        if abs(S["t"][i] - gait.t[k]) < 1e-12:
            assert np.allclose(S["q"][i], gait.q[k], atol=1e-12)
    # and at arbitrary node times through a direct check of the interpolant
    from amber_opt.verify import hermite
    k = 3
    h = gait.t[k + 1] - gait.t[k]
    Q = hermite(gait.q[k], gait.v[k], gait.q[k + 1], gait.v[k + 1], h, np.array([0.0, 1.0]))
    assert np.allclose(Q[0], gait.q[k]) and np.allclose(Q[1], gait.q[k + 1])


def test_resampled_q_is_c1_within_domains(gait):
    S = resample(gait, rate=20000.0)
    t, q, v, D = S["t"], S["q"], S["v"], S["domain"]
    same = D[1:] == D[:-1]
    # v is dq/dt of the interpolant: the finite-difference slope of q agrees with it
    dq = np.diff(q, axis=0) / np.diff(t)[:, None]
    vm = (v[1:] + v[:-1]) / 2
    assert np.abs(dq - vm)[same].max() < 1e-3 * max(1.0, np.abs(v).max())
    # q and its slope are continuous inside a domain (C1), also across nodes
    assert np.abs(np.diff(q, axis=0))[same].max() < 1e-3
    assert np.abs(np.diff(v, axis=0))[same].max() < 0.05 * max(1.0, np.abs(v).max())
    # and the slope equals the gait's v at the nodes
    for k in range(1, len(gait.t) - 1):
        i = int(np.argmin(np.abs(t - gait.t[k])))
        if abs(t[i] - gait.t[k]) < 1e-12 and gait.t[k + 1] > gait.t[k] > gait.t[k - 1]:
            assert np.allclose(v[i], gait.v[k], atol=1e-9)


def test_resample_is_not_linear(gait):
    S = resample(gait, rate=5000.0)
    lin = np.interp(S["t"], gait.t[: gait.nodes[0]], gait.q[: gait.nodes[0], 4])
    m = S["domain"] == 1
    assert np.abs(S["q"][m, 4] - lin[m]).max() > 1e-6


def test_export_csv_and_json(gait, tmp_path):
    p = export(gait, tmp_path / "g.csv", rate=500)
    lines = p.read_text().splitlines()
    header = [ln for ln in lines if ln.startswith("# units:")][0]
    assert "t [s]" in header and "u_l_knee [N m]" in header and "F_l_toe_z [N]" in header
    cols = [ln for ln in lines if not ln.startswith("#")][0].split(",")
    data = np.loadtxt(p, delimiter=",", comments="#", skiprows=len([ln for ln in lines if ln.startswith("#")]) + 1)
    assert data.shape[1] == len(cols) and data[0, 0] == 0.0
    assert abs(data[-1, 0] - gait.step_time) <= 1 / 500 + 1e-9
    j = export(gait, tmp_path / "g.json", rate=100)
    d = json.loads(j.read_text())
    assert set(d["columns"]) == set(cols) and len(d["data"]["t"]) == len(resample(gait, 100)["t"])
    with pytest.raises(ValueError, match="out"):
        export(gait, tmp_path / "g.txt")
    with pytest.raises(ValueError, match="rate"):
        resample(gait, rate=0)


@pytest.mark.parametrize("kind", ["overview", "joints", "phase", "tiles", "forces"])
def test_gait_plots_write_images(gait, tmp_path, kind):
    out = tmp_path / f"{kind}.png"
    fig = gait.plot(kind, out=out)
    assert out.stat().st_size > 5000 and fig.axes
    drawn = [ax for ax in fig.axes if ax.get_visible() and ax.lines]
    assert drawn and all(ax.get_ylabel() for ax in drawn) and any(ax.get_xlabel() for ax in drawn)
    assert all("(" in ax.get_ylabel() for ax in drawn), "every axis names its unit"


def test_animation_writes_gif(gait, tmp_path):
    out = plots.animate(gait, tmp_path / "walk.gif", steps=2, fps=10)
    assert out.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_unknown_plot_kind(gait):
    with pytest.raises(ValueError, match="kind"):
        gait.plot("sideways")
