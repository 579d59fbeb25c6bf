"""Calibration studies that are not tests: where `brittle calibrate` spends its time, and
how the extended law depends on the sweeps k of the non-affinity descriptor.

    .venv/bin/python bench/bench_calibration.py profile [--sizes 6000,50000]
    .venv/bin/python bench/bench_calibration.py sweeps [--conditions 1,2,3,4,5] [--workers 2]

profile: per size (condition-1 packing, phi = 1), seconds for packing generation, the
load-bearing filter, scene build, descriptors and the static solve (one process).
sweeps: for every packing of the conditions (and the held-out set), the non-affinity
r_k for k in SWEEPS (and k = 1024, practically converged), then the extended law fitted
on the conditions with each k; prints the largest |alpha_pred/alpha - 1| on the fit set
and the held-out set (predicted alpha against measured, without re-solving). Markdown.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from brittle.calibration import fits
from brittle.calibration.conditions import PackingSpec, parse_conditions, sweep_specs
from brittle.calibration.descriptors import describe
from brittle.calibration.energy import ReferenceCache, calibration_setup, load_bearing, reference_key
from brittle.dem.packing import radius_for_area_fraction
from brittle.sweep import executor, run_tasks

SWEEPS = (1, 4, 8, 16, 32, 64, 1024)


def profile(n: int) -> dict:
    spec = PackingSpec(1, f"n={n}", n, radius=radius_for_area_fraction(n, 0.1, 0.1))
    t = [time.perf_counter()]
    generated = spec.build()
    t.append(time.perf_counter())
    packing = load_bearing(generated)
    t.append(time.perf_counter())
    run = calibration_setup(packing).build()
    t.append(time.perf_counter())
    describe(run, 1e6)
    t.append(time.perf_counter())
    run.solve_static()
    t.append(time.perf_counter())
    return dict(zip(("n", "packing", "load_bearing", "build", "describe", "solve"), (n, *np.diff(t))))


def sweep_task(spec) -> dict:
    run = calibration_setup(load_bearing(spec.build())).build()
    r = {k: describe(run, 1e6, sweeps=k) for k in SWEEPS}
    s = run.solve_static()
    return {"key": spec.key, "heldout": spec.condition == "heldout", "U_dem": s["energy_dem"],
            "U_affine": r[1]["U_affine"], "U_i": r[1]["U_interface_estimate"],
            "r": {k: d["nonaffinity"] for k, d in r.items()}, "width": spec.width}


def sweeps(conditions, workers):
    specs = sweep_specs(parse_conditions(conditions))
    with executor(workers) as ex:
        rows = run_tasks(ex, sweep_task, specs, weights=[s.n for s in specs], desc="packings")
    cache = ReferenceCache()
    u = {w: cache.get(reference_key(calibration_setup(_box(w)))) ["energy"] for w in {r["width"] for r in rows}}
    print("| k sweeps | lambda | mu | max error, fit set | worst | max error, held-out | worst |")
    print("|---|---|---|---|---|---|---|")
    for k in SWEEPS:
        for part in (False, True):
            sel = [r for r in rows if r["heldout"] == part]
            cols = [np.array([r[c] for r in sel]) for c in ("U_affine", "U_i")]
            rk = np.array([r["r"][k] for r in sel])
            ufem = np.array([u[r["width"]] for r in sel])
            alpha = np.array([r["U_dem"] for r in sel]) / ufem
            if not part:
                law = fits.extended(cols[0], rk, cols[1], alpha, ufem)
            err = alpha / fits.extended_alpha((law["lambda"], law["mu"]), cols[0], rk, cols[1], ufem) - 1
            worst = sel[int(np.argmax(abs(err)))]["key"]
            if not part:
                line = f"| {k} | {law['lambda']:.4f} | {law['mu']:.4f} | {abs(err).max():.2%} | {worst} "
            else:
                print(line + f"| {abs(err).max():.2%} | {worst} |")


def _box(width):
    from brittle.dem.packing import Packing

    return Packing(np.array([0.5 * width]), np.array([0.05]), np.array([1e-3]), width, 0.1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", choices=("profile", "sweeps"))
    ap.add_argument("--sizes", default="6000,50000")
    ap.add_argument("--conditions", default="1,2,3,4,5")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    if args.study == "profile":
        print("| particles | packing (s) | load-bearing (s) | build (s) | descriptors (s) | static solve (s) |")
        print("|---|---|---|---|---|---|")
        for n in map(int, args.sizes.split(",")):
            p = profile(n)
            print(f"| {n} | {p['packing']:.2f} | {p['load_bearing']:.2f} | {p['build']:.2f} | {p['describe']:.2f} "
                  f"| {p['solve']:.2f} |")
    else:
        sweeps(args.conditions, args.workers)


if __name__ == "__main__":
    main()
