"""Fixtures shared by the test folders (tests/<package>/ mirrors the packages).

Packings, materials, bonded simulations and scenes that several test files build, the
interior measurement of a solved hexagonal lattice, and the helpers for files a test
writes and for the JSON line a command prints. Each gives the numbers the tests built
themselves before, bit for bit.
"""
from __future__ import annotations

import json
from types import SimpleNamespace

import pytest

from brittle.coupling.platens import PlatenSpec
from brittle.coupling.scene import Pressure, Scene
from brittle.dem import static
from brittle.dem.bonds import baseline_stiffness, install_bonds
from brittle.dem.material import Material
from brittle.dem.measure import affine_strain, hex_interior_window, virial_stress
from brittle.dem.packing import hex_lattice, radius_for_area_fraction, random_packing
from brittle.dem.simulation import Simulation


# ----- packings, materials, simulations, scenes --------------------------------------------------
@pytest.fixture(scope="session")
def dense_pack():
    """Factory dense_pack(n, size, seed): n equal discs at area fraction 1 in a size x size
    box (the paper's condition 1), relaxed by random_packing."""
    def make(n, size, seed):
        return random_packing(n, size, size, radius=radius_for_area_fraction(n, size, size), seed=seed)
    return make


@pytest.fixture(scope="session")
def breakable_rock():
    """A rock whose bonds break: E = 30 GPa, nu = 0.22, sigma_t = c = 3 MPa, phi = 30 deg."""
    return Material(E=30e9, nu=0.22, tensile_strength=3e6, cohesion=3e6, friction_angle=30.0)


@pytest.fixture(scope="session")
def bonded_sim():
    """Factory bonded_sim(x, y, r, material, gap, **kw) -> (Simulation, Bonds): every pair of
    discs within surface gap `gap` bonded (the material's thickness), the baseline stiffness
    rule and the material's strengths; kw go to Simulation."""
    def make(x, y, r, material, gap, **kw):
        b = install_bonds(x, y, r, gap, material.thickness)
        baseline_stiffness(b, material)
        b.set_strength(material)
        return Simulation(x, y, r, b, material, **kw), b
    return make


@pytest.fixture(scope="session")
def hex_lattice_5cm():
    """A touching hexagonal lattice of about 2000 discs filling a 5 x 5 cm box."""
    return hex_lattice(2000, 0.05, 0.05)


@pytest.fixture
def hex_platen_scene():
    """A 1200-disc hexagonal lattice, 3 x 3 cm (E = 30 GPa, nu = 0.25), between rigid
    frictionless platens under 1 MPa: the scene the lattice closed forms are checked on."""
    p = hex_lattice(1200, 0.03, 0.03)
    return Scene(p, Material(E=30e9, nu=0.25), platens=PlatenSpec(model="rigid"), loading=Pressure(1e6))


@pytest.fixture(scope="session")
def hex_interior():
    """Factory hex_interior(p, b, u): the interior of hexagonal lattice p (hex_interior_window,
    outside the free edges' boundary layer) with bonds b at the static displacements u:
    its affine strain (of the discs inside), its virial stress (of the bonds whose midpoints
    lie inside), the mask of those bonds, the window's area and every bond's energy."""
    def measure(p, b, u):
        xl, xh, yl, yh = hex_interior_window(p)

        def inside(x, y):
            return (x > xl) & (x < xh) & (y > yl) & (y < yh)

        inner = inside(p.x, p.y)
        strain = affine_strain(p.x[inner], p.y[inner], u[0, inner], u[1, inner])
        energy, dn, ds = static.pair_energies(u.T.ravel(), p.x, p.y, b.i, b.j, b.ratio_i, b.kn, b.ks)
        m = inside(0.5 * (p.x[b.i] + p.x[b.j]), 0.5 * (p.y[b.i] + p.y[b.j]))
        area = (xh - xl) * (yh - yl)
        stress = virial_stress(p.x, p.y, b.i[m], b.j[m], b.kn[m] * dn[m], b.ks[m] * ds[m], area=area)
        return SimpleNamespace(strain=strain, stress=stress, bonds=m, area=area, energy=energy)
    return measure


@pytest.fixture
def small_ucs():
    """Keyword arguments of a small, quick uniaxial run (300 discs, strain rate 0.4 /s, 200 records)."""
    return dict(particles=300, strain_rate=0.4, records=200)


# ----- files and commands ----------------------------------------------------------------------
@pytest.fixture
def write_file(tmp_path):
    """write_file(text, name): write text to tmp_path / name and return that path."""
    def write(text, name):
        path = tmp_path / name
        path.write_text(text)
        return path
    return write


@pytest.fixture
def printed_json(capsys):
    """printed_json(): the JSON object on the last line a command printed to stdout (reads,
    and so clears, the captured output)."""
    def read():
        return json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    return read
