"""The five calibration conditions as case scripts, one at a time.

    python -m cases.conditions N [brittle calibrate options]

runs condition N (1 ... 5, calibration.conditions) alone: its packings, the FE
reference, the fits over its runs, the corrected check and the two-parameter demo;
the same as `brittle calibrate --conditions N --no-heldout --out
results/calibrate/condition_N` (held-out packings belong to the full study). Other
options pass through (a later --out wins).
"""
from __future__ import annotations

import sys

from brittle.checks import InputError
from brittle.calibration.conditions import parse_conditions
from brittle.cases import cli


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        chosen = parse_conditions(argv[0] if argv else "")
        if len(chosen) != 1:
            raise InputError(f"condition={argv[0]!r}: give one condition number (1 ... 5); "
                             "for several use `brittle calibrate --conditions`")
    except InputError as exc:
        print(f"usage: python -m cases.conditions N [options]\nerror: {exc}", file=sys.stderr)
        return 2
    n = chosen[0]
    return cli.main(["calibrate", "--conditions", str(n), "--no-heldout", "--out", f"results/calibrate/condition_{n}",
                     *argv[1:]])


if __name__ == "__main__":
    sys.exit(main())
