"""The `brittle` command line: one subcommand per case module.

Each case module exposes `add_parser(subparsers)` that registers its subcommand (ucs
also `ucs-report`) through cases.contract.command, which sets `func`, a callable taking
the parsed arguments and returning a dict; with --json that dict is printed as the
last line of stdout.

Exit status: 0 done; 2 bad input (one line naming the parameter, its value and what is
allowed); 3 a sweep could not finish (a run failed, or its dask scheduler is unreachable
or gone: the runs already finished are kept under the output folder, and the same
command resumes from them).
"""
from __future__ import annotations

import argparse
import importlib
import json
import sys
import time

from brittle.checks import InputError
from brittle.sweep import SweepError

# subcommand name -> module under cases/ that implements it
SUBCOMMANDS = {
    "reference": "brittle.cases.reference",
    "bench": "brittle.cases.bench",
    "calibrate": "brittle.cases.calibrate",
    "ucs": "brittle.cases.ucs",  # and ucs-report
    "run": "brittle.cases.run_scene",
    "gf": "brittle.cases.gf",
    "study": "brittle.cases.study",
    "envelope": "brittle.cases.envelope",
    "size-objectivity": "brittle.cases.size_objectivity",
    "conditions": "brittle.cases.conditions",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="brittle", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for module in SUBCOMMANDS.values():
        importlib.import_module(module).add_parser(sub)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    t0 = time.perf_counter()
    try:
        result = args.func(args)
    except InputError as exc:
        print(f"brittle {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except SweepError as exc:  # a run of a sweep failed, or its scheduler is unreachable or gone
        print(f"brittle {args.command}: error: {exc}", file=sys.stderr)
        return 3
    result.setdefault("wall_time", time.perf_counter() - t0)
    if getattr(args, "json", False):
        print(json.dumps(result, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
