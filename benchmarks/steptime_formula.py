"""Which relation between Table II's dt and its step times holds? (the paper prints both, not the link)

    python benchmarks/steptime_formula.py

Formulas tried, each against the seven rows (residual = formula - paper's step time):
  A. intervals of our transcription: sum_n dt_n * (M_n - 1) / 2 with nodes (21, 21, 21, 5);
  B. dt as the node spacing: sum_n dt_n * (M_n - 1);
  C. B with D4's nodes as the others' (21): sum_n dt_n * 20;
  D. a least-squares fit  T = a (dt_1 + dt_2 + dt_3) + b dt_4 + c  (three parameters on seven rows);
  E. dt as the node spacing of N = (20, 20, 20, 4) nodes: sum_n dt_n (N_n - 1), which is what D's
     slopes (about 19 and 3) point to; and the dt_1 = dt_2 that makes E exact on each row,
     (T - 19 dt_3 - 3 dt_4) / 38, to see whether the printed 0.030 is a rounded common value.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header  # noqa: E402

# Table II of the paper: step time (s), dt per domain (s)
ROWS = {
    "flat": (1.35, [0.030, 0.030, 0.014, 1e-5]),
    "ramp:-0.1": (1.48, [0.030, 0.030, 0.021, 1e-5]),
    "ramp:-0.2": (1.59, [0.030, 0.030, 0.023, 0.023]),
    "ramp:0.1": (1.39, [0.030, 0.030, 0.016, 1e-5]),
    "ramp:0.2": (1.58, [0.030, 0.030, 0.022, 0.028]),
    "stairs:-0.1,0.5": (1.20, [0.030, 0.030, 0.006, 1e-5]),
    "stairs:0.08,0.5": (1.16, [0.030, 0.030, 0.004, 1e-5]),
}


def main():
    print(header())
    T = np.array([v[0] for v in ROWS.values()])
    D = np.array([v[1] for v in ROWS.values()])
    nodes = np.array([21, 21, 21, 5])
    forms = {
        "A  sum dt_n (M_n - 1)/2": D @ ((nodes - 1) / 2),
        "B  sum dt_n (M_n - 1)": D @ (nodes - 1),
        "C  sum dt_n * 20": D @ np.full(4, 20.0),
    }
    X = np.column_stack([D[:, :3].sum(axis=1), D[:, 3], np.ones(len(T))])
    coef, *_ = np.linalg.lstsq(X, T, rcond=None)
    forms[f"D  {coef[0]:.2f} (dt1+dt2+dt3) + {coef[1]:.2f} dt4 + {coef[2]:.3f}"] = X @ coef
    forms["E  sum dt_n (N_n - 1), N = (20, 20, 20, 4)"] = D @ np.array([19.0, 19.0, 19.0, 3.0])
    print(f"{'terrain':<18}{'paper':>7}" + "".join(f"{k.split()[0]:>9}" for k in forms))
    for i, name in enumerate(ROWS):
        print(f"{name:<18}{T[i]:7.2f}" + "".join(f"{v[i]:9.3f}" for v in forms.values()))
    print()
    for k, v in forms.items():
        r = v - T
        print(f"{k:<48} residual: mean {r.mean():+.3f} s, max |r| {np.abs(r).max():.3f} s, rms {np.sqrt(np.mean(r**2)):.3f} s")
    x = (T - 19 * D[:, 2] - 3 * D[:, 3]) / 38
    print(f"\nE exact per row needs dt_1 = dt_2 = {', '.join(f'{v:.4f}' for v in x)} s "
          f"(mean {x.mean():.4f}, spread {x.max() - x.min():.4f}): one common value near 0.0285 on all seven "
          f"terrains, printed as 0.030")


if __name__ == "__main__":
    main()
