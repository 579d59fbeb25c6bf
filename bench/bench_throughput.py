"""Stepping throughput per core on the 13 097-disc uniaxial pack, and where the time goes.

Scene: the one of `brittle bench` (brittle.lab.throughput: radii uniform in [0.228, 0.422] mm in
5 x 10 cm, bonds at the packing's default gap, bottom rows fixed, top rows pushed down at
1 m/s, contacts on, dt = 0.8 dt_crit). The packing is generated once; each of the
`--repeats` timed runs builds a fresh scene from it, warms up 10 steps (Numba cache
load) and times `--steps` steps of Simulation.run. Reported: median (min ... max) of
seconds/step, bond-updates/s = bonds x steps / s, particle-steps/s = N x steps / s, and
the 1/5/15-min load average before each run (the machine is shared).

Profile (--profile, default on): the kernels of one step timed in interleaved rounds
(_interleaved) on fresh copies of the arrays of Simulation.kernel_args(), each in a
compiled loop (no Python between calls):
  pair_step = zero forces + bond_forces + contact_forces (CPU time, process_time); update_step = integrate (+
  fracture bookkeeping, idle here); advance = the whole step as Simulation.run calls it;
plus the contact search (Simulation.rebuild_contacts: cell list + filtering) times the
number of rebuilds in a run. Per-core numbers: NUMBA_NUM_THREADS=1 (set here unless
given; the kernels are serial anyway).

Usage: .venv/bin/python bench/bench_throughput.py [--particles 13097] [--steps 2000]
       [--repeats 3] [--no-profile] [--json]
"""
from __future__ import annotations

import os

for _v in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import copy  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numba  # noqa: E402
import numpy as np  # noqa: E402
from machine import load, revision, uptime  # noqa: E402
from numba import njit  # noqa: E402

from brittle.dem import kernels as kr  # noqa: E402
from brittle.dem.layout import Controls, Threads  # noqa: E402
from brittle.lab.specimens import UCS_PARTICLES, ucs_pack  # noqa: E402
from brittle.lab.throughput import loaded_scene  # noqa: E402


# ----- compiled loops around single kernels (no Python dispatch inside the timing) -----
@njit(cache=True)
def _loop_pair_step(n, step, ctrl, P, B, C, FR, EV, ledger, diag, TH):
    k0 = 0
    for s in range(n):
        k0 = kr.pair_step(step + s, ctrl, P, B, C, FR, EV, ledger, diag, s == n - 1, TH)
    return k0


@njit(cache=True)
def _loop_bonds(n, step, ctrl, P, B, FR, EV, ledger, diag):
    for s in range(n):
        kr.bond_forces(P, B, FR.model, ctrl.mu, ctrl.dt, step + s, s == n - 1, EV, ledger, diag)


@njit(cache=True)
def _loop_contacts(n, ctrl, P, C, ledger, diag):
    for s in range(n):
        kr.contact_forces(P, C, ctrl.mu, ctrl.dt, s == n - 1, ledger, diag)


@njit(cache=True)
def _loop_update(n, k0, ctrl, P, BC, B, FR, EV, ledger, diag, TH):
    for s in range(n):
        kr.update_step(k0, 1.0, ctrl, P, BC, B, FR, EV, ledger, diag, s == n - 1, TH)


@njit(cache=True)
def _loop_integrate(n, ctrl, P, BC, ledger, diag):
    for s in range(n):
        kr.integrate(P, BC, 0.0, 0.0, 1.0, ctrl.dt, 0.0, 0.0, ledger, diag, s == n - 1)


@njit(cache=True, fastmath={"nsz", "arcp", "contract", "afn", "reassoc"}, error_model="numpy")
def _lean_bonds(n, q, v, f, bi, bj, L0, ratio_i, kn, ks, us, dt, check, f_t, f_c, tan_phi):
    """What-if, not the model's kernel: the intact-bond path of dem.kernels.bond_forces
    (same frame, shear increment, forces and moments) without the energy sum and the
    force sum; with check, the tensile / Mohr-Coulomb test too (breaks not handled:
    nothing breaks in this scene)."""
    broken = 0
    for _ in range(n):
        for b in range(bi.shape[0]):
            i = np.uint64(bi[b])
            j = np.uint64(bj[b])
            d, nx, ny, li, lj = kr.pair_frame(q, i, j, ratio_i[b])
            s = us[b] + kr.shear_rate(v, i, j, nx, ny, li, lj) * dt
            fn = kn[b] * (d - L0[b])
            fs = ks[b] * s
            if check and (fn >= f_t[b] or abs(fs) >= f_c[b] - fn * tan_phi[b]):
                broken += 1
            us[b] = s
            kr.apply_pair(f, i, j, fn, fs, nx, ny, li, lj)
    return broken


def _against_target(rate: float, target: float = 1e8) -> str:
    """'1.03x the target (met)' or '0.97x the target (3.0 % short)'."""
    x = rate / target
    return f"{x:.3f}x the target ({'met' if x >= 1.0 else f'{100 * (1 - x):.2g} % short'})"


def _copy(t):
    """The bundle t with copies of its arrays."""
    return type(t)(*(a.copy() if isinstance(a, np.ndarray) else a for a in t))


def _interleaved(parts: dict, rounds: int = 5) -> dict:
    """Minimum CPU time (process_time) of each part over `rounds` rounds, the parts called
    in turn within a round, each call on fresh arguments (parts[name] = (f, make_args)),
    after one warm-up call each. Interleaved, because the machine's speed drifts by up to
    2x within minutes: parts timed minutes apart cannot be subtracted. CPU time, not wall
    time: on the shared machine a contended run's wall time counts the other jobs' slices
    too. Fresh arguments, because a kernel run under frozen forces or velocities moves,
    strains and breaks its copies."""
    for f, make in parts.values():
        f(*make())
    best = dict.fromkeys(parts, np.inf)
    for _ in range(rounds):
        for name, (f, make) in parts.items():
            args = make()
            t0 = time.process_time()
            f(*args)
            best[name] = min(best[name], time.process_time() - t0)
    return best


def profile(sim, steps: int, rounds: int = 5) -> dict:
    """Seconds per step of each kernel, on fresh copies of the simulation's arrays."""
    dt, mu, step = sim.dt, sim.material.mu, sim.step_count
    # the single-kernel loops run undamped, without gravity or a ramp, as the bench scene
    ctrl = Controls(dt, 0, 0.0, 0.0, 0.0, 0.0, mu, np.inf, np.inf)
    k0 = int(sim.ev_count[0])
    serial = Threads(1, np.zeros((0, 3, sim.n)), np.zeros((1, kr.ACC_SIZE)), np.zeros(0, np.int64),
                     np.zeros(1, np.int64))  # the kernels one at a time, on one thread

    def arrays():
        P, BC, B, C, FR, EV = (_copy(t) for t in sim.kernel_args())
        return P, BC, B, C, FR, EV, sim.ledger.copy(), sim.diag.copy()

    def lean(check):
        def make():
            P, BC, B, C, FR, EV, ledger, diag = arrays()
            return (steps, P.q, P.v, P.f, B.i, B.j, B.L0, B.ratio, B.kn, B.ks, B.us, dt, check, B.f_t, B.f_c,
                    B.tan_phi)
        return make

    def twin():
        # the whole compiled step (dem.kernels.advance) as Simulation.advance calls it, on a
        # copy of the simulation whose drift limit is off: one kernel call, no rebuilds
        t = copy.deepcopy(sim)
        t.skin = np.inf
        return (t,)

    def rebuild():
        # contact search: one rebuild (cell list + bond filter + history carry-over)
        return (copy.deepcopy(sim),)

    def fresh(pick):
        return lambda: pick(*arrays())

    parts = {
        "pair_step": (_loop_pair_step, fresh(lambda P, BC, B, C, FR, EV, L, D: (steps, step, ctrl, P, B, C, FR,
                                                                                         EV, L, D, serial))),
        "bond_forces": (_loop_bonds, fresh(lambda P, BC, B, C, FR, EV, L, D: (steps, step, ctrl, P, B, FR, EV,
                                                                                       L, D))),
        "lean_bonds": (_lean_bonds, lean(False)),
        "lean_bonds_checked": (_lean_bonds, lean(True)),
        "contact_forces": (_loop_contacts, fresh(lambda P, BC, B, C, FR, EV, L, D: (steps, ctrl, P, C, L, D))),
        "update_step": (_loop_update, fresh(lambda P, BC, B, C, FR, EV, L, D: (steps, k0, ctrl, P, BC, B, FR,
                                                                                        EV, L, D, serial))),
        "integrate": (_loop_integrate, fresh(lambda P, BC, B, C, FR, EV, L, D: (steps, ctrl, P, BC, L, D))),
        "advance": (lambda t: t.advance(steps), twin),
        "rebuild_contacts_once": (lambda t: t.rebuild_contacts(), rebuild),
    }
    best = _interleaved(parts, rounds)
    return {k: (v if k == "rebuild_contacts_once" else v / steps) for k, v in best.items()}


def timed_run(pack, steps: int) -> dict:
    sim = loaded_scene(pack)
    sim.threads = 1  # per core (the threaded step: brittle bench --threads, bench/bench_scaling.py)
    sim.run(10)  # compile / load the cached kernels
    r0 = sim.rebuilds
    before = load()
    t0, c0 = time.perf_counter(), time.process_time()
    sim.run(steps)
    sec, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"seconds": sec, "cpu_seconds": cpu, "seconds_per_step": sec / steps, "cpu_per_step": cpu / steps,
            "bond_updates_per_second": sim.bonds.n * steps / sec,
            "bond_updates_per_cpu_second": sim.bonds.n * steps / cpu,
            "particle_steps_per_second": sim.n * steps / sec, "load_before": before, "load_after": load(),
            "rebuilds": sim.rebuilds - r0, "sim": sim}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=UCS_PARTICLES)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--no-profile", action="store_true")
    ap.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    args = ap.parse_args(argv)

    print(f"# bench_throughput: {uptime()}; NUMBA_NUM_THREADS={os.environ['NUMBA_NUM_THREADS']}")
    print(f"# {revision()}; python {sys.version.split()[0]}, numpy {np.__version__}, numba {numba.__version__}")
    t0 = time.perf_counter()
    pack = ucs_pack(args.particles, args.seed)
    print(f"packing: {pack.n} discs in {time.perf_counter() - t0:.1f} s")
    runs = [timed_run(pack, args.steps) for _ in range(args.repeats)]
    sim = runs[-1]["sim"]
    nb, nc = int(sim.bonds.n), int(sim.contact_arrays["i"].size)
    print(f"\nN = {sim.n}, bonds = {nb}, contact candidates = {nc}, dt = {sim.dt:.4g} s "
          f"(0.8 dt_crit, dt_crit = {sim.dt_crit:.4g} s), {args.steps} steps per run\n")
    print("| run | wall ms/step | bond-updates/s (wall) | particle-steps/s (wall) | CPU ms/step | "
          "bond-updates/CPU-s | CPU/wall | contact rebuilds | load before | load after |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for k, r in enumerate(runs, 1):
        print(f"| {k} | {1e3 * r['seconds_per_step']:.4f} | {r['bond_updates_per_second'] / 1e6:.2f} M | "
              f"{r['particle_steps_per_second'] / 1e6:.2f} M | {1e3 * r['cpu_per_step']:.4f} | "
              f"{r['bond_updates_per_cpu_second'] / 1e6:.2f} M | {r['cpu_seconds'] / r['seconds']:.2f} | "
              f"{r['rebuilds']} | {r['load_before']} | {r['load_after']} |")
    walls = [r["seconds_per_step"] for r in runs]
    cpus = [r["cpu_per_step"] for r in runs]
    med, cmed = statistics.median(walls), statistics.median(cpus)
    summary = {"particles": sim.n, "bonds": nb, "contacts": nc, "steps": args.steps, "dt": sim.dt,
               "dt_crit": sim.dt_crit, "wall_per_step": walls, "cpu_per_step": cpus,
               "seconds_per_step_median": med, "cpu_per_step_median": cmed,
               "bond_updates_per_second": nb / med, "bond_updates_per_cpu_second": nb / cmed,
               "particle_steps_per_second": sim.n / med, "particle_steps_per_cpu_second": sim.n / cmed,
               "rebuilds_per_run": runs[-1]["rebuilds"], "loads": [r["load_before"] for r in runs]}
    print(f"| **median** | **{1e3 * med:.4f}** ({1e3 * min(walls):.4f} ... {1e3 * max(walls):.4f}) | "
          f"**{nb / med / 1e6:.2f} M** | **{sim.n / med / 1e6:.2f} M** | **{1e3 * cmed:.4f}** | "
          f"**{nb / cmed / 1e6:.2f} M** | | | | |")
    print(f"\nper bond and step (whole step / bonds): {1e9 * med:.0f}/{nb} s = {1e9 * med / nb:.1f} ns wall, "
          f"{1e9 * cmed / nb:.1f} ns CPU; the target 1e8 bond-updates/s is 10 ns: "
          f"{_against_target(nb / med)} (wall), {_against_target(nb / cmed)} (CPU)")

    if not args.no_profile:
        prof = profile(sim, args.steps)
        summary["profile"] = prof
        whole = cmed
        rb = prof["rebuild_contacts_once"] * runs[-1]["rebuilds"] / args.steps
        print(f"\nProfile (load {load()}): CPU time of each kernel in a compiled loop of {args.steps} calls, "
              "best of 5 interleaved rounds, on fresh copies of the arrays; shares of the median CPU time "
              "per step\n")
        print("| part | CPU µs/step | share | ns per item |")
        print("|---|---|---|---|")
        zero = prof["pair_step"] - prof["bond_forces"] - prof["contact_forces"]
        rows = [("bond_forces (normal + shear + moments, strength checks, energy)", prof["bond_forces"], nb, "bond"),
                ("  what-if: intact-bond path only, no energy / force sums / strength test", prof["lean_bonds"],
                 nb, "bond"),
                ("  what-if: same + tensile / Mohr-Coulomb test", prof["lean_bonds_checked"], nb, "bond"),
                ("contact_forces (unbonded candidates)", prof["contact_forces"], nc, "contact"),
                ("zeroing f (pair_step - bonds - contacts)", zero, sim.n, "particle"),
                ("= pair_step", prof["pair_step"], nb, "bond"),
                ("integrate (leapfrog, damping, KE, boundary work)", prof["integrate"], sim.n, "particle"),
                ("= update_step (integrate + idle fracture bookkeeping)", prof["update_step"], sim.n, "particle"),
                ("= advance (compiled step: pair_step + update_step + status)", prof["advance"], nb, "bond"),
                (f"contact search: {1e3 * prof['rebuild_contacts_once']:.2f} ms x {runs[-1]['rebuilds']} "
                 f"rebuilds / {args.steps} steps", rb, sim.n, "particle"),
                ("Simulation.run (median CPU time above)", whole, nb, "bond")]
        for name, t, cnt, unit in rows:
            print(f"| {name} | {1e6 * t:.1f} | {100 * t / whole:.0f} % | {1e9 * t / max(cnt, 1):.1f} per {unit} |")
        rest = whole - prof["advance"] - rb
        print(f"| rest: Python between chunks, cache effects (run - advance - search) | {1e6 * rest:.1f} | "
              f"{100 * rest / whole:.0f} % | |")
    summary["uptime_end"] = uptime()
    print(f"\n# end: {summary['uptime_end']}")
    if args.json:
        print(json.dumps(summary))


if __name__ == "__main__":
    main()
