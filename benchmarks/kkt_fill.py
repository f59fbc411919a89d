"""What each block costs MUMPS: the factor size of IPOPT's KKT system with every block, and with each
block family left out, at the first iterations of one solve (flat seed 0, paper nodes).

    python benchmarks/kkt_fill.py [--drop between_node_dynamics midpoint_distance ...] [--ipopt key=value ...]

The factor size (MUMPS's INFO(9), doubles held for the factorization) does not depend on the
machine's load, so this screen runs beside anything. Leaving a block out gives an NLP that is not
the gait problem (the solve is capped at 3 iterations and thrown away); it says how much of the
factorization each family of rows costs, the first thing to know before reformulating one.
Every row: the block left out, the factor size at the first three factorizations, IPOPT's counts
of variables and rows.
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import header, parse_kv  # noqa: E402

FAMILIES = ["", "between_node_dynamics", "contact_acceleration", "midpoint_distance", "contact_slip",
            "between_node_cone", "between_node_power", "between_node_torque", "contact_velocity"]

CHILD = r"""
import json, sys
import amber_opt.nlp.problem as P
drop, opts = json.loads(sys.argv[1]), json.loads(sys.argv[2])
make = P.make_blocks
P.make_blocks = lambda *a, **k: [b for b in make(*a, **k) if b.name not in drop]
from amber_opt import Flat, solve_gait
o = dict(max_iter=3, print_level=0, output_file=sys.argv[3], file_print_level=8)
o.update(opts)
solve_gait(Flat(), seed=0, ipopt_options=o, refine=0)
"""


def one(drop: list, opts: dict) -> str:
    import json
    with tempfile.TemporaryDirectory() as d:
        log = Path(d) / "ipopt.txt"
        subprocess.run([sys.executable, "-c", CHILD, json.dumps(drop), json.dumps(opts), str(log)], check=True,
                       capture_output=True)
        txt = log.read_text()
    fac = re.findall(r"INFO\(9\)\) = (\d+)", txt)[:3]
    nvar = re.findall(r"Total number of variables\.+:\s+(\d+)", txt)
    neq = re.findall(r"Total number of equality constraints\.+:\s+(\d+)", txt)
    nin = re.findall(r"Total number of inequality constraints\.+:\s+(\d+)", txt)
    name = ",".join(drop) or "(every block)"
    return (f"{name:<28} factor doubles {' '.join(f'{int(f):>9,}' for f in fac)}   "
            f"variables {nvar[0] if nvar else '?'}, equalities {neq[0] if neq else '?'}, "
            f"inequalities {nin[0] if nin else '?'}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--drop", nargs="*", default=None, help="block names to leave out, one row each")
    p.add_argument("--ipopt", nargs="*", default=[], help="IPOPT options key=value (e.g. mumps_pivot_order=2)")
    a = p.parse_args(argv)
    print(header(), flush=True)
    opts = parse_kv(a.ipopt)
    print(f"IPOPT options over the defaults: {opts}", flush=True)
    for d in ([""] + a.drop if a.drop is not None else FAMILIES):
        print(one([d] if d else [], opts), flush=True)


if __name__ == "__main__":
    main()
