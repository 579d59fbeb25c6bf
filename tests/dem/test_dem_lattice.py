"""Hexagonal lattice: elastic constants against the closed forms of docs/theory.md."""
import math

import numpy as np
import pytest

from brittle.dem.bonds import install_bonds
from brittle.dem.material import Material
from brittle.dem.measure import isotropic_moduli
from brittle.dem.packing import hex_lattice
from brittle.dem.simulation import Simulation

KN = 1e10


def lattice_sim(n=2000, ratio=0.5, size=0.05, p=None, **kw):
    """Hexagonal lattice of n discs in a size x size box (or the lattice p), bonds kn = KN and ks = ratio kn."""
    p = hex_lattice(n, size, size) if p is None else p
    b = install_bonds(p.x, p.y, p.r, gap=1e-6 * p.r[0])
    b.kn[:] = KN
    b.ks[:] = ratio * KN
    return p, b, Simulation(p.x, p.y, p.r, b, Material(), contacts=False, **kw)


def uniaxial(sim, p, force):
    y = p.y
    bottom = y < y.min() + 0.1 * p.r[0]
    top = y > y.max() - 0.1 * p.r[0]
    sim.fix(bottom, dofs=("y",))
    sim.fix(np.flatnonzero(bottom)[0], dofs=("x",))
    sim.set_load(top, fy=-force / top.sum())
    return bottom, top


def closed_form(ratio):
    kn, ks = KN, ratio * KN
    return 2 * math.sqrt(3) * kn * (kn + ks) / (3 * kn + ks), (kn - ks) / (3 * kn + ks)


@pytest.mark.parametrize("ratio", [0.0, 0.12, 0.5, 1.0])
def test_hex_lattice_moduli_from_interior(ratio, hex_lattice_5cm, hex_interior):
    """Interior strain (affine fit of particle displacements) and interior virial stress
    give E_2D, nu_2D; the free edges' boundary layer is outside the window."""
    p, b, sim = lattice_sim(ratio=ratio, p=hex_lattice_5cm)
    assert p.n >= 2000
    F = 1e3
    bottom, top = uniaxial(sim, p, force=F)
    u = sim.solve_static()["u"]
    inside = hex_interior(p, b, u)
    strain, stress, area = inside.strain, inside.stress, inside.area
    assert inside.bonds.sum() == pytest.approx(3 * area / (math.sqrt(3) / 2 * p.info["spacing"] ** 2), abs=0.5)
    E, nu = isotropic_moduli(stress, strain)
    E_th, nu_th = closed_form(ratio)
    assert E == pytest.approx(E_th, rel=5e-3)
    assert nu == pytest.approx(nu_th, abs=5e-3 * max(nu_th, 0.1))
    # the interior is close to uniaxial stress; the whole specimen is softer (boundary layer)
    assert abs(stress[0, 0]) < 0.02 * abs(stress[1, 1])
    H = p.y[top].mean() - p.y[bottom].mean()
    E_whole = (F / (p.info["columns"] * p.info["spacing"])) / (-(u[1, top].mean() - u[1, bottom].mean()) / H)
    assert 0.95 * E_th < E_whole < E_th


def test_energy_conservation_undamped():
    p, b, sim = lattice_sim(n=1050, ratio=0.3, safety=0.5)
    assert p.n >= 1000
    rng = np.random.default_rng(1)
    sim.v[:2] = rng.normal(0.0, 1e-3, size=(2, p.n))
    sim.v[:2] -= sim.v[:2].mean(axis=1, keepdims=True)
    sim.run(1)
    e0 = sim.energy()
    total0 = e0["bond_energy"] + e0["kinetic_energy"]
    rec = sim.run(100_000, record_every=1000)
    total = rec["bond_energy"] + rec["kinetic_energy"]
    assert np.max(np.abs(total - total0)) < 1e-3 * total0
    assert rec["bond_energy"][-1] > 0.1 * total0  # energy really moves between the two forms


def test_internal_forces_sum_to_zero_every_step():
    p, b, sim = lattice_sim(n=400, ratio=0.4)
    uniaxial(sim, p, force=1e4)
    rng = np.random.default_rng(2)
    sim.v[:] = rng.normal(0.0, 1e-2, size=sim.v.shape)
    for _ in range(50):
        sim.run(1)
        scale = np.abs(sim.f[:2]).sum()
        assert np.all(np.abs(sim.f[:2].sum(axis=1)) < 1e-12 * scale)


def test_dynamic_relaxation_reaches_static_energy():
    p, b, sim = lattice_sim(n=300, ratio=0.5, safety=0.9)
    uniaxial(sim, p, force=1e4)
    static_energy = sim.solve_static()["energy"]
    sim.relax(tol=1e-6)
    assert sim.energy()["bond_energy"] == pytest.approx(static_energy, rel=1e-3)


def test_stable_at_095_of_critical_timestep():
    p, b, sim = lattice_sim(n=300, ratio=1.0)
    sim.dt = 0.95 * sim.dt_crit
    rng = np.random.default_rng(3)
    sim.v[:] = rng.normal(0.0, 1e-3, size=sim.v.shape)
    sim.run(1)
    e0 = sim.energy()["bond_energy"] + sim.energy()["kinetic_energy"]
    sim.run(100_000)
    e = sim.energy()
    assert np.all(np.isfinite(sim.q))
    assert e["bond_energy"] + e["kinetic_energy"] == pytest.approx(e0, rel=0.05)


def test_gershgorin_bound_is_safe_for_the_lattice():
    """docs/theory.md ('Closed forms'): exact dt_crit/sqrt(m/kn) = 0.816 (ks = 0) ... 0.408
    (ks = kn); the bound is below."""
    for ratio, exact in [(0.0, 0.816), (0.12, 0.801), (0.5, 0.577), (1.0, 0.408)]:
        p, b, sim = lattice_sim(n=400, ratio=ratio)
        scaled = sim.dt_crit / math.sqrt(sim.m[0, 0] / KN)
        assert 0.6 * exact < scaled <= exact * 1.001
