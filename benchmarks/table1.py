"""The paper's Table I beside ours, for each contact transcription.

    python benchmarks/table1.py

Counts are as IPOPT sees them: free variables exclude variables whose bounds
are equal (IPOPT removes them), constraints exclude rows with no finite bound.
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header  # noqa: E402

from amber_opt.paper import TABLE_I as PAPER  # noqa: E402


def main():
    print(header())
    from amber_opt import Flat, GaitNLP
    cols = {}
    for tr in ("index1", "endpoint", "literal"):
        cols[tr] = GaitNLP(Flat(), nodes=(21, 21, 21, 5), transcription=tr).summary()
    keys = ["variables", "free_variables", "constraints", "equality", "inequality", "unbounded_rows",
            "nonzeros_free", "density", "domains", "nodes"]
    print(f"{'':<16}{'paper':>12}" + "".join(f"{k:>14}" for k in cols))
    for k in keys:
        pv = PAPER.get(k, "")
        row = f"{k:<16}{str(pv):>12}"
        for tr, s in cols.items():
            v = s[k]
            v = f"{100 * v:.2f}%" if k == "density" else str(v)
            row += f"{v:>14}"
        print(row)
    print("\nrows per block (index1):")
    for k, v in cols["index1"]["rows_per_block"].items():
        print(f"  {k:<22}{v:>6}")


if __name__ == "__main__":
    main()
