"""jetshape command line: one subcommand per pipeline product.

Each command module provides `add_parser(subparsers)` and `run(args) -> int`.
Exit status: 0 done; 2 bad spec or usage; 3 a required check failed (e.g. not
certified with --require-certificate, or an invalid table image); 4 no
shippable solution.
"""
from __future__ import annotations

import argparse
import sys

from . import spec as spec_mod
from .atomic import write_atomic
from .report import ReportCommand
from .codegen import GenerateCommand
from .solve import NoSolution, solve
from .uplink import InspectCommand, UplinkCommand

EXIT_SPEC = 2
EXIT_CHECK = 3
EXIT_NO_SOLUTION = 4


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        print(f"jetshape: error: {message}", file=sys.stderr)
        sys.exit(EXIT_SPEC)


def warn_uncertified(solution) -> None:
    bar = "!" * 72
    print(f"{bar}\nWARNING: the solution is NOT CERTIFIED time-optimal: {solution.certificate.reason}\n{bar}", file=sys.stderr)


def certified_solution(args):
    """Load and solve args.spec; None (after the warning) if --require-certificate fails."""
    solution = solve(spec_mod.load(args.spec))
    if not solution.certificate.certified:
        warn_uncertified(solution)
        if getattr(args, "require_certificate", False):
            return None
    return solution


class SolveCommand:
    name = "solve"

    @staticmethod
    def add_parser(sub):
        s = sub.add_parser("solve", help="solve a spec and print the switch table")
        s.add_argument("spec", help="spec file (TOML), see docs/spec.md")
        s.add_argument("--json", action="store_true", help="print JSON (schema jetshape.solution/1)")
        s.add_argument("-o", "--output", help="write to this file instead of standard output")
        s.add_argument("--require-certificate", action="store_true", help="exit 3 unless certified time-optimal")

    @staticmethod
    def run(args) -> int:
        solution = certified_solution(args)
        if solution is None:
            return EXIT_CHECK
        text = solution.to_json() if args.json else solution.summary()
        if args.output:
            write_atomic(args.output, text)
        else:
            sys.stdout.write(text)
        return 0


COMMANDS = [SolveCommand, GenerateCommand, UplinkCommand, InspectCommand, ReportCommand]


def main(argv=None) -> int:
    parser = _Parser(prog="jetshape", description="Robust time-optimal thruster switch tables for flexible spacecraft.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for command in COMMANDS:
        command.add_parser(sub)
    args = parser.parse_args(argv)
    run = {c.name: c.run for c in COMMANDS}[args.command]
    try:
        return run(args)
    except spec_mod.SpecError as e:
        print(f"jetshape: spec error: {e}", file=sys.stderr)
        return EXIT_SPEC
    except NoSolution as e:
        print(f"jetshape: no solution: {e}", file=sys.stderr)
        return EXIT_NO_SOLUTION


if __name__ == "__main__":
    sys.exit(main())
