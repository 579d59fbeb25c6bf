"""Hexagonal lattice between free edges: interior E_2D, nu_2D against the closed forms of docs/theory.md,
and the whole specimen's modulus (the free edges' boundary layer). Prints markdown.

    .venv/bin/python bench/bench_lattice.py [--n 2000]
"""
import argparse
import math

from brittle.dem import static
from brittle.dem.bonds import install_bonds
from brittle.dem.material import Material
from brittle.dem.measure import affine_strain, hex_interior_window, isotropic_moduli, virial_stress
from brittle.dem.packing import hex_lattice
from brittle.dem.simulation import Simulation

KN = 1e10


def measure(n, ratio, force=1e3):
    p = hex_lattice(n, 0.05, 0.05)
    b = install_bonds(p.x, p.y, p.r, gap=1e-6 * p.r[0])
    b.kn[:], b.ks[:] = KN, ratio * KN
    sim = Simulation(p.x, p.y, p.r, b, Material(), contacts=False)
    bottom, top = p.y < p.y.min() + 0.1 * p.r[0], p.y > p.y.max() - 0.1 * p.r[0]
    sim.fix(bottom, dofs=("y",))
    sim.fix(bottom.nonzero()[0][0], dofs=("x",))
    sim.set_load(top, fy=-force / top.sum())
    u = sim.solve_static()["u"]
    xl, xh, yl, yh = hex_interior_window(p)
    inside = lambda x, y: (x > xl) & (x < xh) & (y > yl) & (y < yh)  # noqa: E731
    inner = inside(p.x, p.y)
    eps = affine_strain(p.x[inner], p.y[inner], u[0, inner], u[1, inner])
    _, dn, ds = static.pair_energies(u.T.ravel(), p.x, p.y, b.i, b.j, b.ratio_i, b.kn, b.ks)
    m = inside(0.5 * (p.x[b.i] + p.x[b.j]), 0.5 * (p.y[b.i] + p.y[b.j]))
    sig = virial_stress(p.x, p.y, b.i[m], b.j[m], b.kn[m] * dn[m], b.ks[m] * ds[m], (xh - xl) * (yh - yl))
    E, nu = isotropic_moduli(sig, eps)
    kn, ks = KN, ratio * KN
    E_th, nu_th = 2 * math.sqrt(3) * kn * (kn + ks) / (3 * kn + ks), (kn - ks) / (3 * kn + ks)
    H = p.y[top].mean() - p.y[bottom].mean()
    E_whole = force / (p.info["columns"] * p.info["spacing"]) / (-(u[1, top].mean() - u[1, bottom].mean()) / H)
    return p.n, E / E_th - 1, nu, nu_th, E_whole / E_th - 1, sig[0, 0] / sig[1, 1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=2000)
    n = ap.parse_args().n
    print("| ks/kn | particles | interior E_2D vs theory | interior ν | theory ν | whole-specimen E vs theory "
          "| interior σxx/σyy |\n|---|---|---|---|---|---|---|")
    for ratio in (0.0, 0.12, 0.5, 1.0):
        N, dE, nu, nu_th, dW, lat = measure(n, ratio)
        print(f"| {ratio} | {N} | {dE:+.2e} | {nu:.5f} | {nu_th:.5f} | {dW:+.2%} | {lat:+.2e} |")


if __name__ == "__main__":
    main()
