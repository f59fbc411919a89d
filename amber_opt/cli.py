"""The ``amber-opt`` command line."""
from __future__ import annotations

import argparse
import sys


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no traceback
        sys.stderr.write(f"amber-opt: error: {message}\n")
        sys.exit(2)


def _summary(args) -> int:
    from .model import load_amber3
    mass = None if args.file_mass else args.mass
    robot = load_amber3(total_mass=mass)
    print(robot.summary())
    return 0


def parse_terrain(text: str):
    """flat | ramp:ALPHA (rad) | stairs:H[,W[,PROFILE]] (m)."""
    from .terrain import parse_terrain as parse
    return parse(text, name="--terrain")


def _parse_nodes(text: str):
    try:
        return tuple(int(k) for k in text.split(","))
    except ValueError:
        raise ValueError(f"--nodes: expected odd integers like 21,21,21,5, got {text!r}") from None


def _parse_kv(items, flag):
    import ast
    out = {}
    for it in items or []:
        k, sep, v = it.partition("=")
        if not sep or not k:
            raise ValueError(f"{flag}: expected KEY=VALUE, got {it!r}")
        try:
            out[k] = ast.literal_eval(v)
        except Exception:
            out[k] = v
    return out


def _solve(args) -> int:
    from pathlib import Path
    from .solve import solve_gait
    terrain = parse_terrain(args.terrain)
    nodes = _parse_nodes(args.nodes)
    out = Path(args.out)
    if not out.parent.exists():
        raise ValueError(f"--out: directory {str(out.parent)!r} does not exist")
    gait = solve_gait(terrain, seed=args.seed, nodes=nodes, ipopt_options=_parse_kv(args.ipopt, "--ipopt"),
                      **_parse_kv(args.set, "--set"))
    path = gait.save(out)
    print(gait.summary())
    print(f"wrote {path}{'' if gait.success else '  (not converged)'}")
    return 0 if gait.success else 1


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="amber-opt", description="Hybrid trajectory optimisation of AMBER 3 walking gaits.")
    sub = p.add_subparsers(dest="cmd", parser_class=_Parser)
    s = sub.add_parser("summary", help="print the robot model summary",
                       description="Print the AMBER 3 model: mass, dofs, contact frames, standing hip height.\n"
                                   "example: amber-opt summary --mass 33.4",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("--mass", type=float, default=33.4, help="total mass in kg (default 33.4, the paper's)")
    s.add_argument("--file-mass", action="store_true", help="keep the parameter file's masses (28.181 kg)")
    s.set_defaults(func=_summary)
    v = sub.add_parser("solve", help="solve one periodic step from a seeded random guess",
                       description="Solve one periodic walking step and write the gait (.npz).\n"
                                   "exit 0: converged, 1: solver failure (file still written), 2: bad input\n"
                                   "examples:\n  amber-opt solve --terrain flat --seed 0 --out flat.npz\n"
                                   "  amber-opt solve --terrain ramp:0.1 --nodes 21,21,21,5 --set d_min=0.8 "
                                   "--ipopt max_iter=2000",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    v.add_argument("--terrain", default="flat", help="flat | ramp:ALPHA (rad) | stairs:H[,W[,PROFILE]] (m; PROFILE smooth|literal)")
    v.add_argument("--seed", type=int, default=0, help="seed of the random initial guess")
    v.add_argument("--nodes", default="21,21,21,5", help="odd node counts per domain")
    v.add_argument("--out", default="gait.npz", help="output gait file (.npz)")
    v.add_argument("--ipopt", nargs="*", default=[], metavar="KEY=VALUE", help="IPOPT options")
    v.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="NLP settings (see amber_opt.nlp.Settings)")
    v.set_defaults(func=_solve)
    return p


def main(argv=None) -> int:
    p = build_parser()
    args = p.parse_args(argv)
    if not getattr(args, "func", None):
        p.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (ValueError, TypeError, FileNotFoundError) as e:
        sys.stderr.write(f"amber-opt: error: {e}\n")
        return 2


if __name__ == "__main__":
    sys.exit(main())
