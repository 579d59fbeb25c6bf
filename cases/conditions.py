"""`brittle conditions N`: one of the five calibration conditions alone.

Runs condition N (1 ... 5, brittle.calibration.conditions): its packings, the FE
reference, the fits over its runs, the corrected check and the two-parameter demo; the
same as `brittle calibrate --conditions N --no-heldout --out results/calibrate/condition_N`
(held-out packings belong to the full study). The other options are calibrate's.
"""
from __future__ import annotations

from brittle.calibration.conditions import CONDITIONS
from brittle.cases import calibrate
from brittle.cases.contract import command


def add_parser(sub):
    p = command(sub, "conditions", run, sweep=True, out="", help="one calibration condition alone")
    p.add_argument("condition", type=int, choices=CONDITIONS, help="the condition, 1 ... 5")
    calibrate.add_options(p)
    return p


def run(args) -> dict:
    args.conditions, args.heldout = str(args.condition), False
    args.out = args.out or f"results/calibrate/condition_{args.condition}"
    return calibrate.run(args)
