"""Cost against particle count N: explicit time per step, and the coupled static solve.

1. Time per step: the `brittle bench` scene (brittle.lab.throughput.loaded_scene:
   bonds at the default gap, bottom rows held, top rows pushed at 1 m/s, contacts on,
   dt = 0.8 dt_crit) on the uniaxial pack scaled to N discs (radii uniform in
   [0.228, 0.422] mm, box 5 x 10 cm x sqrt(N / 13097): brittle.lab.specimens.ucs_pack) for
   N <= --random-max (default 50 000). Above that dem.packing.random_packing is too slow
   for this script (about 22 s at 50 000 and several minutes at 100 000 on this
   machine), so the large N use dem.packing.hex_lattice in the same box (equal discs,
   touching) with every centre moved by a uniform random offset of +-0.5 % of the
   spacing (all six neighbours stay bonded; coordination 6 instead of about 4.9), and
   one hex row at the largest random N shows the lattice/random difference, and one
   'hex-shuffled' row at the largest N (the same lattice numbered at random) what memory
   order costs (the lattice is numbered row by row, random packings along a space curve). Steps per
   timing: 2000 x 13097 / N clipped to [200, 2000]; median of --repeats.
2. Static solve: the calibration setup (coupling.scene.calibration_scene: E = 30 GPa,
   nu = 0.3, steel FE platens 'fe-static', frictionless interface, 1 MPa) on N equal
   discs in 10 x 10 cm with the radius of area fraction 1.0 (calibration condition 1);
   random packings up to --random-max, hex lattices of that radius (overlapping, as in
   calibration condition 3) with the same +-0.5 % offsets above. Timed apart:
   Scene.build() (bonds, Simulation, FE platens, interface, time step) and
   CoupledRun.solve_static() (assembly + SuperLU + energies), once each (--static-repeats).
Fits: least squares of log t = a + b log N, per family and over all rows.
Times are wall (perf_counter) and CPU (process_time); single thread (NUMBA_NUM_THREADS=1,
OMP/OpenBLAS 1); the load averages are printed with every row (the machine is shared).

Usage: .venv/bin/python bench/bench_scaling.py [--max-n 200000] [--random-max 50000]
       [--repeats 3] [--static-repeats 1] [--skip-dynamic] [--skip-static] [--json]
"""
from __future__ import annotations

import os

for _v in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numba  # noqa: E402
import numpy as np  # noqa: E402
from machine import clock, load, print_table, revision, since, uptime  # noqa: E402

from brittle.coupling.platens import PlatenSpec  # noqa: E402
from brittle.coupling.scene import Pressure, calibration_scene  # noqa: E402
from brittle.dem.packing import Packing, hex_lattice, radius_for_area_fraction, random_packing  # noqa: E402
from brittle.lab.specimens import UCS_HEIGHT, UCS_PARTICLES, UCS_WIDTH, ucs_pack  # noqa: E402
from brittle.lab.throughput import loaded_scene  # noqa: E402

DYNAMIC_N = (3000, 6000, 13097, 25000, 50000, 100000, 200000)
STATIC_N = (3000, 6000, 13097, 25000, 50000, 100000, 200000)
JITTER = 0.005  # of the lattice spacing


def jittered(p: Packing, seed=1) -> Packing:
    """The lattice with every centre moved by uniform +-JITTER x spacing in x and y."""
    a = p.info["spacing"]
    rng = np.random.default_rng(seed)
    x = p.x + rng.uniform(-JITTER * a, JITTER * a, p.n)
    y = p.y + rng.uniform(-JITTER * a, JITTER * a, p.n)
    q = Packing(x, y, p.r, p.width, p.height, dict(p.info))
    q.info["generator"] = f"hex_lattice + {JITTER * 100:g} % jitter"
    return q


def shuffled(p: Packing, seed=2) -> Packing:
    """The same discs numbered at random (what-if: no memory locality)."""
    o = np.random.default_rng(seed).permutation(p.n)
    q = Packing(p.x[o], p.y[o], p.r[o], p.width, p.height, dict(p.info))
    q.info["generator"] += ", numbered at random"
    return q


def ucs_hex(n) -> Packing:
    s = math.sqrt(n / UCS_PARTICLES)
    return jittered(hex_lattice(n, UCS_WIDTH * s, UCS_HEIGHT * s))


def calibration_pack(n, kind, seed=1) -> Packing:
    r = radius_for_area_fraction(n, 0.1, 0.1, 1.0)
    if kind == "random":
        return random_packing(n, 0.1, 0.1, radius=r, seed=seed)
    return jittered(hex_lattice(n, 0.1, 0.1, radius=r), seed)


def fit(ns, ts):
    """(b, a): log t = a + b log N by least squares; None for fewer than 2 points."""
    if len(ns) < 2:
        return None
    b, a = np.polyfit(np.log(np.asarray(ns, float)), np.log(np.asarray(ts, float)), 1)
    return float(b), float(a)


def fmt_fit(name, ns, ts):
    f = fit(ns, ts)
    if f is None:
        return f"{name}: fewer than 2 points"
    return f"{name}: t ∝ N^{f[0]:.2f} (N = {min(ns)} ... {max(ns)}, {len(ns)} points)"


def dynamic(sizes, random_max, repeats, extra_hex):
    rows = []
    plan = [(n, "random") for n in sizes if n <= random_max] + [(n, "hex") for n in sizes if n > random_max]
    if extra_hex and any(k == "random" for _, k in plan) and any(k == "hex" for _, k in plan):
        nmax = max(n for n, k in plan if k == "random")
        plan.append((nmax, "hex"))
        plan.append((max(n for n, k in plan if k == "hex"), "hex-shuffled"))
    for n, kind in plan:
        t = clock()
        pack = ucs_pack(n) if kind == "random" else (ucs_hex(n) if kind == "hex" else shuffled(ucs_hex(n)))
        gen = since(t)
        steps = int(min(2000, max(200, round(2000 * UCS_PARTICLES / n))))
        walls, cpus = [], []
        loads = [load()]
        for _ in range(repeats):
            t = clock()
            sim = loaded_scene(pack)
            build = since(t)
            sim.run(10)
            r0 = sim.rebuilds
            t = clock()
            sim.run(steps)
            w, c = since(t)
            walls.append(w / steps)
            cpus.append(c / steps)
            loads.append(load())
        row = {"n": pack.n, "kind": kind, "bonds": int(sim.bonds.n), "contacts": int(sim.contact_arrays["i"].size),
               "steps": steps, "wall": statistics.median(walls), "cpu": statistics.median(cpus), "walls": walls,
               "cpus": cpus,
               "rebuilds": sim.rebuilds - r0, "generate_s": gen[0], "build_s": build[0], "loads": loads,
               "dt": sim.dt}
        rows.append(row)
        print(f"  dynamic {kind:6s} N={pack.n:7d}: {1e3 * row['wall']:.3f} ms/step wall, {1e3 * row['cpu']:.3f} CPU "
              f"(packing {gen[0]:.1f} s, scene {build[0]:.1f} s), load {loads[-1]}", flush=True)
    return rows


def static(sizes, random_max, repeats, extra_hex):
    rows = []
    plan = [(n, "random") for n in sizes if n <= random_max] + [(n, "hex") for n in sizes if n > random_max]
    if extra_hex and any(k == "random" for _, k in plan) and any(k == "hex" for _, k in plan):
        plan.append((max(n for n, k in plan if k == "random"), "hex"))
    for n, kind in plan:
        t = clock()
        pack = calibration_pack(n, kind)
        gen = since(t)
        best = None
        for _ in range(repeats):
            l0 = load()
            scene = calibration_scene(pack, platens=PlatenSpec(model="fe-static"), interface="frictionless",
                                      loading=Pressure(1e6))
            t = clock()
            run = scene.build()
            build = since(t)
            t = clock()
            s = run.solve_static()
            solve = since(t)
            if best is None or solve[0] < best["solve_wall"]:
                best = {"n": pack.n, "kind": kind, "bonds": int(run.dem.bonds.n),
                        "dofs": 3 * pack.n + 2 * run.pl.n, "platen_nodes": int(run.pl.n),
                        "build_wall": build[0], "build_cpu": build[1], "solve_wall": solve[0], "solve_cpu": solve[1],
                        "energy_dem": s["energy_dem"], "reaction_error": abs(s["reaction_bottom"] - s["applied_force"])
                        / s["applied_force"], "generate_s": gen[0], "load_before": l0, "load_after": load()}
            del run, s
        rows.append(best)
        print(f"  static  {kind:6s} N={pack.n:7d}: build {best['build_wall']:.2f} s, solve {best['solve_wall']:.2f} s "
              f"wall ({best['solve_cpu']:.2f} CPU), packing {gen[0]:.1f} s, load {best['load_after']}", flush=True)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-n", type=int, default=200_000)
    ap.add_argument("--min-n", type=int, default=3000)
    ap.add_argument("--random-max", type=int, default=50_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--static-repeats", type=int, default=1)
    ap.add_argument("--no-extra-hex", action="store_true", help="skip the hex row at the largest random N")
    ap.add_argument("--skip-dynamic", action="store_true")
    ap.add_argument("--skip-static", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    t_all = time.perf_counter()
    print(f"# bench_scaling: {uptime()}; NUMBA_NUM_THREADS={os.environ['NUMBA_NUM_THREADS']}")
    print(f"# {revision()}; python {sys.version.split()[0]}, numpy {np.__version__}, numba {numba.__version__}")
    random_packing(100, 0.01, 0.01, radius=5e-4, seed=0)  # compile / load the packing kernels
    out = {}
    if not args.skip_dynamic:
        sizes = [n for n in DYNAMIC_N if args.min_n <= n <= args.max_n]
        rows = dynamic(sizes, args.random_max, args.repeats, not args.no_extra_hex)
        out["dynamic"] = rows
        print_table("Time per explicit step against N (brittle bench scene)",
                    ["N", "packing", "bonds", "bonds/N", "steps", "wall ms/step", "CPU ms/step (min)",
                     "CPU ns per bond-step", "bond-updates/CPU-s", "particle-steps/CPU-s", "contact rebuilds",
                     "load before → after"],
                    ([str(r["n"]), r["kind"], str(r["bonds"]), f"{r['bonds'] / r['n']:.2f}", str(r["steps"]),
                      f"{1e3 * r['wall']:.3f}", f"{1e3 * r['cpu']:.3f} ({1e3 * min(r['cpus']):.3f})",
                      f"{1e9 * r['cpu'] / r['bonds']:.1f}", f"{r['bonds'] / r['cpu'] / 1e6:.1f} M",
                      f"{r['n'] / r['cpu'] / 1e6:.1f} M", str(r["rebuilds"]), f"{r['loads'][0]} → {r['loads'][-1]}"]
                     for r in rows))
        rnd = [r for r in rows if r["kind"] == "random"]
        hx = [r for r in rows if r["kind"] == "hex"]
        main_rows = [r for r in rows if r["kind"] == "random" or (r["kind"] == "hex" and r["n"] > args.random_max)]
        print()
        for name, sel in (("random packs", rnd), ("hex lattices", hx), ("all (random to the largest random N, hex "
                                                                      "above)", main_rows)):
            print("- " + fmt_fit(f"CPU time per step, {name}", [r["n"] for r in sel], [r["cpu"] for r in sel]))
            print("- " + fmt_fit(f"wall time per step, {name}", [r["n"] for r in sel], [r["wall"] for r in sel]))
        print("- " + fmt_fit("CPU time per bond-step, all", [r["n"] for r in main_rows],
                             [r["cpu"] / r["bonds"] for r in main_rows]).replace("t ∝", "t/bonds ∝"))
    if not args.skip_static:
        sizes = [n for n in STATIC_N if args.min_n <= n <= args.max_n]
        rows = static(sizes, args.random_max, args.static_repeats, not args.no_extra_hex)
        out["static"] = rows
        print_table("Static solve against N (calibration setup, fe-static steel platens, frictionless, 1 MPa)",
                    ["N", "packing", "bonds", "DOFs (3N + 2 platen nodes)", "build wall s", "solve_static wall s",
                     "solve_static CPU s", "U_dem (J/m)", "reaction error", "load before → after"],
                    ([str(r["n"]), r["kind"], str(r["bonds"]), str(r["dofs"]), f"{r['build_wall']:.2f}",
                      f"{r['solve_wall']:.2f}", f"{r['solve_cpu']:.2f}", f"{r['energy_dem']:.6f}",
                      f"{r['reaction_error']:.1e}", f"{r['load_before']} → {r['load_after']}"] for r in rows))
        main_rows = [r for r in rows if not (r["kind"] == "hex" and r["n"] <= args.random_max)]
        rnd = [r for r in rows if r["kind"] == "random"]
        print()
        for name, sel in (("random packs", rnd), ("all (random to the largest random N, hex above)", main_rows)):
            print("- " + fmt_fit(f"solve_static wall, {name}", [r["n"] for r in sel], [r["solve_wall"] for r in sel]))
            print("- " + fmt_fit(f"solve_static CPU, {name}", [r["n"] for r in sel], [r["solve_cpu"] for r in sel]))
            print("- " + fmt_fit(f"build wall, {name}", [r["n"] for r in sel], [r["build_wall"] for r in sel]))
    print(f"\n# end: {uptime()}; whole script {time.perf_counter() - t_all:.0f} s")
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
