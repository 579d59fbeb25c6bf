"""`brittle envelope`: the assembly's own failure envelope from biaxial tests and the band
angle it predicts (brittle.lab.envelope)."""

from __future__ import annotations

from brittle.cases.contract import command
from brittle.lab.compression import STRAIN_RATE
from brittle.lab.envelope import envelope, table
from brittle.lab.specimens import UCS_PARTICLES


def add_parser(sub):
    p = command(sub, "envelope", run, sweep=True,
                help="failure envelope of the assembly by biaxial tests, and its band angle")
    p.add_argument("--seeds", type=int, nargs="+", default=[1])
    p.add_argument("--confinements", type=float, nargs="+", default=[0.0, 1e6, 2e6, 4e6],
                   help="lateral pressures, Pa (default %(default)s)")
    p.add_argument("--particles", type=int, default=UCS_PARTICLES)
    p.add_argument("--strain-rate", type=float, default=STRAIN_RATE,
                   help="axial strain rate, 1/s (default %(default)g)")
    p.add_argument("--platens", choices=("none", "steel"), default="none")


def run(args) -> dict:
    res = envelope(args.seeds, args.confinements, workers=args.workers, scheduler=args.scheduler, out=args.out,
                   strain_rate=args.strain_rate,
                   particles=args.particles, platens=args.platens)
    if not args.json:
        print(table(res))
    return res
