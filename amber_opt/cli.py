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
