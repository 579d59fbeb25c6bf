"""Benchmark and mesh study of `brittle reference`; prints markdown tables on stdout.

1. Timing: `brittle reference --elements 91612 --interface I --json` run as a fresh
   process for each interface (wall time includes interpreter start, imports, meshing,
   assembly, solve and writing the VTU), with the phase times it reports.
2. Convergence (bonded interface): specimen and total strain energy on meshes of
   91612 * 2^k specimen triangles (h shrinking by sqrt(2) per step). The observed
   order q of each consecutive triple (h1 > h2 > h3) solves
       (U1 - U2) / (U2 - U3) = (h1^q - h2^q) / (h2^q - h3^q)   (successive differences),
   with h = sqrt(W H / N) from the counts reached; U_inf is the Richardson value
   U3 + (U3 - U2) h3^q / (h2^q - h3^q) of the finest triple.

    .venv/bin/python bench/bench_reference.py [--repeat 1] [--steps -4 -3 -2 -1 0 1 2]
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time

from scipy.optimize import brentq

from brittle.fem.reference import DEFAULT_ELEMENTS, INTERFACES, solve_reference


def log(message):
    print(f"[bench_reference] {message}", file=sys.stderr, flush=True)


def timing(repeat: int) -> str:
    rows = ["| interface | specimen elements | wall (s) | mesh (s) | assemble (s) | solve (s) | energy (J/m) "
            "| vs analytic | reaction error |", "|---|---|---|---|---|---|---|---|---|"]
    for interface in INTERFACES:
        walls = []
        for _ in range(repeat):
            with tempfile.TemporaryDirectory() as out:
                cmd = [sys.executable, "-m", "brittle.cases.cli", "reference", "--elements", str(DEFAULT_ELEMENTS),
                       "--interface", interface, "--out", out, "--json"]
                start = time.perf_counter()
                done = subprocess.run(cmd, check=True, capture_output=True, text=True)
                walls.append(time.perf_counter() - start)
            s = json.loads(done.stdout.strip().splitlines()[-1])
            log(f"{interface}: {walls[-1]:.1f} s")
        t = s["timings"]
        wall = f"{min(walls):.1f}" if repeat == 1 else f"{min(walls):.1f} … {max(walls):.1f}"
        rows.append(f"| {interface} | {s['specimen_elements']} | {wall} | {t['mesh']:.1f} | {t['assemble']:.2f} "
                    f"| {t['solve']:.1f} | {s['energy']:.6f} | {s['relative_error']:+.2e} "
                    f"| {s['reaction_error']:.1e} |")
    return "\n".join(rows)


def order(u, h) -> float:
    """Observed order q of three values u on sizes h (coarse to fine), successive differences."""
    ratio = (u[0] - u[1]) / (u[1] - u[2])
    if ratio <= 0:
        return math.nan  # not in the asymptotic range (oscillating)
    return brentq(lambda q: (h[0] ** q - h[1] ** q) / (h[1] ** q - h[2] ** q) - ratio, 0.05, 10.0)


def convergence(steps) -> str:
    runs = []
    for k in sorted(steps):
        target = round(DEFAULT_ELEMENTS * 2.0**k)
        start = time.perf_counter()
        s = solve_reference(interface="bonded", elements=target).summary()
        log(f"bonded, {target} target: {s['specimen_elements']} elements, {time.perf_counter() - start:.1f} s")
        runs.append((target, s, math.sqrt(0.1 * 0.1 / s["specimen_elements"]), time.perf_counter() - start))
    h = [r[2] for r in runs]
    lines = []
    for key, label in (("energy", "specimen"), ("energy_total", "total")):
        u = [r[1][key] for r in runs]
        q = [math.nan, math.nan] + [order(u[i - 2:i + 1], h[i - 2:i + 1]) for i in range(2, len(u))]
        q_last = q[-1]
        u_inf = u[-1] + (u[-1] - u[-2]) * h[-1] ** q_last / (h[-2] ** q_last - h[-1] ** q_last)
        lines.append((label, u, q, u_inf))
    rows = ["| target | specimen elements | h = sqrt(A/N) (mm) | U specimen (J/m) | q specimen | U total (J/m) "
            "| q total | specimen vs U_inf | s |", "|---|---|---|---|---|---|---|---|---|"]
    (_, us, qs, us_inf), (_, ut, qt, _) = lines
    for i, (target, s, hi, wall) in enumerate(runs):
        fmt = lambda x: "" if math.isnan(x) else f"{x:.2f}"  # noqa: E731
        rows.append(f"| {target} | {s['specimen_elements']} | {1e3 * hi:.3f} | {us[i]:.7f} | {fmt(qs[i])} "
                    f"| {ut[i]:.7f} | {fmt(qt[i])} | {(us[i] - us_inf) / us_inf:+.2e} | {wall:.1f} |")
    analytic = runs[-1][1]["analytic"]
    rows.append("")
    rows.append(f"Richardson (finest triple): specimen U_inf = {us_inf:.7f} J/m "
                f"({(us_inf - analytic) / analytic:+.3%} vs the free-face analytic {analytic:.5f}); "
                f"q on row i uses rows i-2, i-1, i.")
    return "\n".join(rows)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=1, help="timed runs per interface (default 1)")
    p.add_argument("--steps", type=int, nargs="+", default=[-4, -3, -2, -1, 0, 1, 2],
                   help="meshes of 91612 * 2^k specimen triangles (default -4 … 2)")
    args = p.parse_args(argv)
    print("### Timing: `brittle reference --elements 91612` (fresh process)\n")
    print(timing(args.repeat))
    print("\n### Mesh convergence, bonded interface\n")
    print(convergence(args.steps))


if __name__ == "__main__":
    main()
