"""Static solve against dynamic relaxation on the calibration setup at 6 000 discs.

Setup: calibration_scene (coupling.scene): 6 000 equal discs, radius of area fraction 1.0
in 10 x 10 cm (dem.packing.random_packing, seed 1, as calibration condition 1/3), E = 30
GPa, nu = 0.3, rho = 2500, steel FE platens 'fe-static' (2 cm, 210 GPa), frictionless
interface, 1 MPa on the top platen. Contacts are off (unbreakable bonds).

- static: Scene.build() then CoupledRun.solve_static() (one sparse solve of bonds,
  interface springs and platens together); median of --repeats; one more call split
  into assembly (global_stiffness) and SuperLU factorisations (timed by wrappers).
- dynamic relaxation: Scene.build() with Pressure(1e6, ramp_steps=R) then
  CoupledRun.relax(tol=1e-5) (Cundall local damping 0.7 until the unbalanced-force
  ratio < tol, checked every 200 steps, not before the ramp is over), for each R of
  --ramps; one run each. The middle ramp's run is then relaxed on to the --tight
  tolerances (how the energy difference behaves as the ratio falls), and a what-if
  re-solves the quasi-static platens every 10 steps instead of every step (--qs-every).
Diagnostics: where the relaxed state departs from the static one (discs with one bond,
open interface contacts), and a what-if of SuperLU orderings on the static system.
Energies: specimen = bonds + interface springs (U_dem, as calibration.energy), platens
apart; difference DR - static relative to static.
Times: wall (perf_counter) and CPU (process_time), single thread; load averages printed.

Usage: .venv/bin/python bench/bench_static.py [--n 6000] [--ramps 500,2000,5000] [--tol 1e-5]
       [--tight 1e-6,1e-7,1e-8] [--qs-every 1,10] [--no-orderings] [--repeats 3] [--json]
"""
from __future__ import annotations

import os

for _v in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402

import numba  # noqa: E402
import numpy as np  # noqa: E402
from machine import clock, load, revision, since, uptime  # noqa: E402

from brittle.coupling.platens import PlatenSpec  # noqa: E402
from brittle.coupling.scene import Pressure, calibration_scene  # noqa: E402
from brittle.dem.packing import radius_for_area_fraction, random_packing  # noqa: E402


def scene(pack, ramp=0, qs_every=1):
    return calibration_scene(pack, platens=PlatenSpec(model="fe-static"), interface="frictionless",
                             loading=Pressure(1e6, ramp_steps=ramp), quasi_static_every=qs_every)


def split_solve(pack):
    """One more CoupledRun.solve_static() on a fresh build, with the SuperLU factorisations
    (scipy.sparse.linalg.splu as dem.static calls it) and CoupledRun.global_stiffness timed
    by wrappers: whatever solve_supported does (a plain factorisation; when that fails as
    singular or leaves a residual, a regularised one and refinement) is seen as it runs."""
    from brittle.dem import static as dstatic
    run = scene(pack).build()
    calls, assembly = [], []
    orig_splu, orig_K = dstatic.spla.splu, run.global_stiffness

    def splu(A, *a, **kw):
        t = clock()
        try:
            lu = orig_splu(A, *a, **kw)
        except RuntimeError as e:
            calls.append((since(t), f"failed: {e}"))
            raise
        calls.append((since(t), f"nnz(L+U) {lu.L.nnz + lu.U.nnz}"))
        return lu

    def global_stiffness(*a, **kw):
        t = clock()
        out = orig_K(*a, **kw)
        assembly.append(since(t))
        return out

    dstatic.spla.splu = splu
    run.global_stiffness = global_stiffness
    try:
        t = clock()
        run.solve_static()
        total = since(t)
    finally:
        dstatic.spla.splu = orig_splu
        del run.global_stiffness
    return {"total": total, "assembly": assembly, "splu": calls}


def mechanisms(run, s) -> str:
    """Where the relaxed state departs from the static one: discs with fewer than two
    bonds, the disc whose displacement differs most, and interface contacts open in the
    relaxed state (gap above its stress-free value: no force) vs in tension in the static
    solution (the linear springs carry it)."""
    b = run.dem.bonds
    n = run.dem.n
    Z = np.bincount(b.i, minlength=n) + np.bincount(b.j, minlength=n)
    du = np.abs(run.dem.displacement[:2] - s["u"][:2]).max(axis=0)
    k = int(np.argmax(du))
    lines = [f"\nRelaxed (last, tightest) state vs static: discs with 0 / 1 bond: {int((Z == 0).sum())} / "
             f"{int((Z == 1).sum())}; largest |u_DR - u_static| {du[k]:.3g} m at disc {k} ({int(Z[k])} bond(s), "
             f"rotation {run.dem.displacement[2, k]:+.3g} rad in DR, {s['u'][2, k]:+.3g} static; typical |u| "
             f"{np.abs(s['u'][:2]).mean():.3g} m); next largest {np.sort(du)[-2]:.3g} m"]
    try:
        from brittle.coupling import interface as itf
        pl, it, q = run.pl, run.iface, run.dem.q
        *_, dist = itf.contact_frames(q, it["p"], it["face"], pl.face_start, pl.face_sign, pl.fX0, pl.fowner,
                                      pl.q, pl.q0)
        gap = dist - run.dem.r[it["p"]] - it["g0"]
        is_open = np.flatnonzero(gap >= 0)
        lines.append(f"interface contacts open in the relaxed state: {is_open.size} of {gap.size}"
                     + (" (discs " + ", ".join(f"{int(it['p'][c])} with {int(Z[it['p'][c]])} bond(s)"
                                               for c in is_open) + ")" if is_open.size else ""))
    except Exception as e:  # internal API: report, do not fail the benchmark
        lines.append(f"interface contacts: not inspected ({type(e).__name__}: {e})")
    return "\n".join(lines)


def orderings(run) -> str:
    """What-if for the solver owner: SuperLU on the same free-DOF system (regularised as
    solve_supported regularises it) with COLAMD (the default) and with MMD on A^T + A in
    symmetric mode (K is symmetric): CPU time of factorisation + solve and fill."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    sim = run.dem
    K, _ = run.global_stiffness()
    f = np.concatenate([sim.external_forces().T.ravel(), run.pl.fext0[:2].T.ravel()])
    fixed = np.concatenate([sim.fixed.T.ravel(), run.pl.fixed[:2].T.ravel()])
    diag = K.diagonal()
    free = np.flatnonzero(~(fixed | (diag <= 1e-14 * diag.max())))
    Kff = K[free][:, free].tocsc()
    A = (Kff + 1e-12 * Kff.diagonal().mean() * sp.identity(free.size, format="csc")).tocsc()
    out = [f"\nWhat-if, SuperLU orderings on the regularised static system ({free.size} DOFs, nnz {A.nnz}):"]
    for name, kw in (("COLAMD (solve_supported)", dict(permc_spec="COLAMD")),
                     ("MMD_AT_PLUS_A, SymmetricMode, diag_pivot_thresh=0",
                      dict(permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True)))):
        t = clock()
        lu = spla.splu(A, **kw)
        x = lu.solve(f[free])
        w, c = since(t)
        res = np.linalg.norm(Kff @ x - f[free]) / np.linalg.norm(f[free])
        out.append(f"- {name}: {w:.3f} s wall, {c:.3f} s CPU, nnz(L+U) {lu.L.nnz + lu.U.nnz}, residual {res:.1e}")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=6000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--ramps", default="500,2000,5000")
    ap.add_argument("--tol", type=float, default=1e-5)
    ap.add_argument("--tight", default="1e-6,1e-7,1e-8",
                    help="the middle ramp's run relaxed on to these tolerances ('' to skip)")
    ap.add_argument("--qs-every", default="1,10",
                    help="what-if: Scene.quasi_static_every values for the middle ramp (1 = the default)")
    ap.add_argument("--no-orderings", dest="orderings", action="store_false",
                    help="skip the SuperLU ordering what-if")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    args.qs_every = [int(s) for s in args.qs_every.split(",") if s.strip()]
    args.tight = [float(s) for s in args.tight.split(",") if s.strip()]
    ramps = [int(s) for s in args.ramps.split(",") if s.strip()]
    print(f"# bench_static: {uptime()}; NUMBA_NUM_THREADS={os.environ['NUMBA_NUM_THREADS']}")
    print(f"# {revision()}; python {sys.version.split()[0]}, numpy {np.__version__}, numba {numba.__version__}")
    t = clock()
    r = radius_for_area_fraction(args.n, 0.1, 0.1, 1.0)
    pack = random_packing(args.n, 0.1, 0.1, radius=r, seed=args.seed)
    print(f"packing: {pack.n} discs, r = {r * 1e3:.4f} mm, area fraction {pack.area_fraction:.4f}, "
          f"{since(t)[0]:.1f} s")
    scene(pack).build().solve_static()  # warm-up: imports, Numba cache loads, gmsh

    static_rows = []
    for _ in range(args.repeats):
        l0 = load()
        t = clock()
        run = scene(pack).build()
        build = since(t)
        t = clock()
        s = run.solve_static()
        solve = since(t)
        static_rows.append({"build": build, "solve": solve, "s": s, "load": (l0, load()), "run": run})
    split = split_solve(pack)
    run = static_rows[-1]["run"]
    s = static_rows[-1]["s"]
    u_static = s["energy_dem"]
    med = lambda key, k: statistics.median(x[key][k] for x in static_rows)  # noqa: E731
    nb = int(run.dem.bonds.n)
    print(f"scene: {nb} bonds, {run.iface['p'].size} interface contacts, {run.pl.n} platen nodes, "
          f"dt = {run.dt:.4g} s (dt_crit {run.dt_crit:.4g} s), {3 * pack.n + 2 * run.pl.n} DOFs")

    dr_rows = []
    relaxed = None
    mid = ramps[len(ramps) // 2]
    plan = [(R, args.tol, 1) for R in ramps] + [(mid, args.tol, k) for k in args.qs_every if k != 1]

    def record(run, R, tol, qs, steps, build, relax, l0, cont=False):
        e = run.energy()
        dr_rows.append({"ramp": R, "tol": tol, "qs_every": qs, "steps": steps, "build": build, "relax": relax,
                        "continued": cont, "ratio": run.unbalanced_force_ratio(), "U_bonds": e["bond_energy"],
                        "U_interface": e["interface_energy"], "U_platens": e["platen_energy"],
                        "U_dem": e["bond_energy"] + e["interface_energy"], "kinetic": e["kinetic_energy"],
                        "residual_fraction": e["residual_fraction"], "reaction": run.reaction_bottom(),
                        "load": (l0, load())})
        print(f"  relax ramp {R} tol {tol:g} quasi_static_every {qs}: {steps} steps, {relax[0]:.2f} s wall, "
              f"load {load()}", flush=True)

    for R, tol, qs in plan:
        l0 = load()
        t = clock()
        run = scene(pack, R, qs).build()
        build = since(t)
        t = clock()
        steps = run.relax(tol=tol)
        relax = since(t)
        record(run, R, tol, qs, steps, build, relax, l0)
        if R == mid and qs == 1:  # go on relaxing the same run to the tighter tolerances
            for tight in args.tight:
                l0 = load()
                steps += run.relax(tol=tight)
                record(run, R, tight, qs, steps, build, since(t), l0, cont=True)
            relaxed = run

    print(f"\n### Static solve vs dynamic relaxation, {pack.n} discs (calibration setup, fe-static steel platens, "
          "frictionless, 1 MPa)\n")
    print("| method | steps | build wall s | solve / relax wall s | CPU s | ms per step (wall) | "
          "U_bonds (J/m) | U_interface (J/m) | U_dem = specimen (J/m) | U_dem − static (rel.) | U_platens (J/m) | "
          "bottom reaction / p W t − 1 | load before → after |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    F = s["applied_force"]
    print(f"| solve_static (median of {args.repeats}) | – | {med('build', 0):.3f} | {med('solve', 0):.3f} | "
          f"{med('solve', 1):.3f} | – | {s['energy_bonds']:.7f} | {s['energy_interface']:.7f} | {u_static:.7f} | 0 | "
          f"{s['energy_platens']:.7f} | {s['reaction_bottom'] / F - 1:.1e} | {static_rows[0]['load'][0]} → "
          f"{static_rows[-1]['load'][1]} |")
    for d in dr_rows:
        qs = "" if d["qs_every"] == 1 else f", quasi_static_every={d['qs_every']}"
        qs += " (same run, relaxed on; steps and times cumulative)" if d["continued"] else ""
        print(f"| relax(tol={d['tol']:g}), ramp_steps={d['ramp']}{qs} | {d['steps']} | {d['build'][0]:.3f} | "
              f"{d['relax'][0]:.2f} | {d['relax'][1]:.2f} | {1e3 * d['relax'][0] / d['steps']:.3f} | "
              f"{d['U_bonds']:.7f} | {d['U_interface']:.7f} | {d['U_dem']:.7f} | {d['U_dem'] / u_static - 1:+.2e} | "
              f"{d['U_platens']:.7f} | {d['reaction'] / F - 1:.1e} | {d['load'][0]} → {d['load'][1]} |")
    asm = sum(w for w, _c in split["assembly"])
    lu = sum(w for (w, _c), _m in split["splu"])
    print(f"\nsolve_static split (one more call, timed inside): {split['total'][0]:.3f} s wall = global_stiffness "
          f"{asm:.3f} s + {len(split['splu'])} SuperLU factorisation(s) "
          + " + ".join(f"{w:.3f} s ({msg})" for (w, _c), msg in split["splu"])
          + f" + the rest (DOF selection, triangular solves, refinement, energies) "
            f"{split['total'][0] - asm - lu:.3f} s")
    best = min(d["relax"][0] for d in dr_rows if d["tol"] == args.tol and d["qs_every"] == 1)
    print(f"fastest relax at tol {args.tol:g} / solve_static (wall): {best / med('solve', 0):.1f}x; "
          f"unbalanced-force ratio at the end of each relax: "
          + ", ".join(f"{d['ratio']:.2e}" for d in dr_rows))
    if relaxed is not None:
        print(mechanisms(relaxed, s))
    if args.orderings:
        print(orderings(static_rows[-1]["run"]))
    print(f"\n# end: {uptime()}")
    if args.json:
        out = {"n": pack.n, "bonds": nb, "static": {"build_wall": med("build", 0), "solve_wall": med("solve", 0),
                                                    "solve_cpu": med("solve", 1), "U_bonds": s["energy_bonds"],
                                                    "U_interface": s["energy_interface"], "U_dem": u_static,
                                                    "U_platens": s["energy_platens"],
                                                    "split": split},
               "relax": [{k: v for k, v in d.items()} for d in dr_rows]}
        print(json.dumps(out))


if __name__ == "__main__":
    main()
