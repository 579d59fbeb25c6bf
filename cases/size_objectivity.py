"""`brittle size-objectivity`: the fracture energy's size objectivity by notched direct
tension at several resolutions and bond models (brittle.lab.size_objectivity)."""
from __future__ import annotations

import sys
import time
from dataclasses import asdict, replace
from pathlib import Path

from brittle import checks
from brittle.atomic import write_json
from brittle.cases.contract import command
from brittle.lab.size_objectivity import RADII, VELOCITY, report, study, write_outputs
from brittle.lab.specimens import MATERIAL, MODELS, Specimen, discs_for_radius


def add_parser(sub):
    p = command(sub, "size-objectivity", run, sweep=True,
                help="size objectivity of the fracture energy: notched tension at several resolutions")
    p.add_argument("--radii", type=float, nargs="+", default=[r * 1e3 for r in RADII], help="mean radii, mm")
    p.add_argument("--models", nargs="+", default=list(MODELS), choices=list(MODELS))
    p.add_argument("--velocity", type=float, default=VELOCITY, help="top velocity, m/s (default %(default)g)")
    p.add_argument("--gf", type=float, default=MATERIAL.fracture_energy, help="G_f, J/m^2 (default %(default)g)")
    p.add_argument("--damping", type=float, default=None,
                   help="local damping for every model (default: 0.7 brittle and softening, 0 correction)")
    p.add_argument("--width", type=float, default=Specimen.width, help="m (default %(default)g)")
    p.add_argument("--height", type=float, default=Specimen.height, help="m (default %(default)g)")
    p.add_argument("--single-notch", action="store_true", help="one edge notch instead of two")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--no-rate-check", action="store_true", help="skip the velocity halving on the coarsest")
    return p


def run(args) -> dict:
    t0 = time.perf_counter()
    material = replace(MATERIAL, fracture_energy=checks.positive("gf", args.gf))
    specimen = Specimen(width=checks.positive("width", args.width), height=checks.positive("height", args.height),
                        double=not args.single_notch)
    if args.damping is not None:
        checks.in_range("damping", args.damping, 0.0, 1.0, hi_open=True)
    checks.distinct("models", args.models)
    for r in checks.distinct("radii", args.radii):  # the user's radii are in mm: a refusal says so
        try:
            discs_for_radius(checks.positive("radii", r) * 1e-3, specimen)
        except checks.InputError as exc:
            raise checks.InputError(f"radii: {r:g} mm: {exc}") from None
    res = study([r * 1e-3 for r in args.radii], args.models, checks.positive("velocity", args.velocity),
                specimen=specimen, material=material, seed=args.seed, local_damping=args.damping,
                rate_check=not args.no_rate_check, workers=args.workers, scheduler=args.scheduler,
                store=Path(args.out) / "runs")
    files = write_outputs(Path(args.out), res, args.gf)
    print(report(res), file=sys.stderr if args.json else sys.stdout)
    summary = {"rows": [{k: v for k, v in r.items() if k != "curve"} for r in res["rows"]],
               "rate_check": res["rate_check"], "specimen": asdict(specimen), "gf": args.gf, "files": files,
               "wall_time": time.perf_counter() - t0}
    write_json(Path(args.out) / "size_objectivity.json", summary)
    return summary
