"""Biaxial tests: the confining pressure on the side faces (Scene.confinement), which discs
carry it on a lattice whose faces are known, and the equal-biaxial closed form of the
hexagonal lattice (the envelope fit of biaxial runs: tests/lab/test_envelope.py)."""
import math

import numpy as np
import pytest

from brittle.checks import InputError
from brittle.coupling.scene import Pressure, Scene
from brittle.dem import kernels as kr
from brittle.dem.material import Material
from brittle.dem.packing import hex_lattice


def test_side_faces_carry_the_pressure_over_the_height():
    """Each face's bonded discs carry p H t inward in x (H: the discs' height), shared by
    diameter; nothing in y; no net force."""
    from brittle.lab.specimens import ucs_pack

    p = ucs_pack(600, seed=3)
    mat = Material(E=30e9, nu=0.2, thickness=0.01)
    run = Scene(p, mat, platens=None, loading=Pressure(1e6), confinement=2e6).build()
    left, right = run.side_particles
    x0, y0, x1, y1 = p.extent
    fx = run.dem.fext[0]
    assert fx[left].sum() == pytest.approx(2e6 * (y1 - y0) * 0.01, rel=1e-12)
    assert fx[right].sum() == pytest.approx(-2e6 * (y1 - y0) * 0.01, rel=1e-12)
    assert np.all(fx[left] > 0) and np.all(fx[right] < 0)
    assert fx[left] / p.r[left] == pytest.approx(np.full(left.size, fx[left][0] / p.r[left][0]), rel=1e-12)
    others = np.setdiff1d(np.arange(p.n), np.concatenate([left, right]))
    assert np.all(fx[others] == 0.0)
    assert left.size > 10 and right.size > 10
    assert Scene(p, mat, platens=None).build().side_particles is None  # default: no confinement
    with pytest.raises(InputError, match="confinement=-1"):
        Scene(p, mat, platens=None, confinement=-1.0)


def test_side_faces_of_a_hex_lattice_are_its_outer_columns_less_a_dangling_disc():
    """On a hexagonal lattice the left face is the first disc of every even row and the right
    face the last disc of every odd row (odd rows are shifted half a spacing right); with the
    second disc of the bottom row removed, the bottom row's first disc hangs on one bond and
    carries no share (a load on it would drive a mechanism)."""
    from brittle.dem.packing import Packing

    h = hex_lattice(400, 0.02, 0.02)
    a, pitch = h.info["spacing"], h.info["row_pitch"]
    row = np.rint((h.y - h.y.min()) / pitch).astype(int)
    first = np.array([np.flatnonzero(row == k)[np.argmin(h.x[row == k])] for k in range(h.info["rows"])])
    last = np.array([np.flatnonzero(row == k)[np.argmax(h.x[row == k])] for k in range(h.info["rows"])])
    second = np.flatnonzero((row == 0) & np.isclose(h.x, h.x[first[0]] + a))
    assert second.size == 1
    keep = np.setdiff1d(np.arange(h.n), second)
    p = Packing(h.x[keep], h.y[keep], h.r[keep], h.width, h.height)
    new = np.full(h.n, -1)
    new[keep] = np.arange(keep.size)  # the lattice's index -> the packing's
    run = Scene(p, Material(E=30e9, nu=0.2, thickness=0.01), platens=None, loading=Pressure(1e6),
                confinement=1e6).build()
    b = run.dem.bonds
    assert np.count_nonzero((b.i == new[first[0]]) | (b.j == new[first[0]])) == 1  # it hangs on one bond
    left, right = run.side_particles
    np.testing.assert_array_equal(left, np.sort(new[first[2::2]]))  # even rows but the bottom one
    np.testing.assert_array_equal(right, np.sort(new[last[1::2]]))
    assert run.dem.fext[0, new[first[0]]] == 0.0


def test_biaxial_pressure_on_the_hex_lattice(hex_lattice_5cm, hex_interior):
    """Top pressure p and confinement p: the interior carries sigma_xx = -p t (the side
    force p H t over the rows' height; 1 % for the lattice's edges) and sigma_yy = the top
    force over the columns' width, and strains by the closed form of both
    (docs/theory.md, 'Closed forms': E_2D = 2 sqrt(3) kn (kn + ks)/(3 kn + ks), nu_2D = (kn - ks)/(3 kn + ks))."""
    p = hex_lattice_5cm
    mat = Material(E=30e9, nu=0.2, thickness=0.01)
    pr = 1e6
    run = Scene(p, mat, platens=None, loading=Pressure(pr), confinement=pr, gap=1e-6 * p.r[0]).build()
    b = run.dem.bonds
    kn, ks = b.kn[0], b.ks[0]
    assert np.allclose(b.kn, kn, rtol=1e-12) and np.allclose(b.ks, ks, rtol=1e-12)
    u = run.solve_static()["u"]
    inside = hex_interior(p, b, u)
    strain, stress = inside.strain, inside.stress
    a, pitch = p.info["spacing"], p.info["row_pitch"]
    x0, y0, x1, y1 = p.extent
    side = pr * (y1 - y0) * mat.thickness / (p.info["rows"] * pitch)
    top = -run.dem.fext[1].sum() / (p.info["columns"] * a)
    assert stress[0, 0] == pytest.approx(-side, rel=0.01) and stress[1, 1] == pytest.approx(-top, rel=0.01)
    E2, nu2 = 2 * math.sqrt(3) * kn * (kn + ks) / (3 * kn + ks), (kn - ks) / (3 * kn + ks)
    sxx, syy = stress[0, 0], stress[1, 1]
    assert strain[0, 0] == pytest.approx((sxx - nu2 * syy) / E2, rel=5e-3)
    assert strain[1, 1] == pytest.approx((syy - nu2 * sxx) / E2, rel=5e-3)
    # the lattice's side faces are staggered (the left face's discs on even rows, the right's on
    # odd rows): the two side loads form a couple, which the bottom supports carry, and shear
    # the lattice a little
    assert abs(strain[0, 1]) < 0.05 * abs(strain[0, 0])
    # without the confinement the sides are free: sigma_xx vanishes
    free = Scene(p, mat, platens=None, loading=Pressure(pr), gap=1e-6 * p.r[0]).build()
    s0 = hex_interior(p, b, free.solve_static()["u"]).stress
    assert abs(s0[0, 0]) < 0.02 * abs(s0[1, 1])


def test_confined_steel_platen_run_measures_its_last_step_and_closes_the_ledger():
    """With FE steel platens (the coupled loop) and a confinement: after a call, the
    particles' and the platens' unbalanced force are those of the call's last step (free
    and loaded DOFs, ramped loads), and the energy ledger closes."""
    from brittle.lab.compression import build
    from brittle.lab.specimens import UCS_MATERIAL, ucs_pack

    run = build(ucs_pack(300), UCS_MATERIAL, platens="steel", strain_rate=0.4, confinement=1e6)
    sim, pl = run.dem, run.pl
    assert pl.dynamic
    for steps in (5, 400):
        run.run(steps)
        ramp = kr.ramp_factor(sim.step_count - 1, run.ramp_steps)
        free = ~sim.fixed[:2]
        expect = np.abs(sim.f[:2] + ramp * sim.fext[:2])[free].sum()
        assert sim.diag[kr.SUM_UNBALANCED] == pytest.approx(expect, rel=1e-12) and sim.diag[kr.N_FREE] == free.sum()
        pfree = ~pl.fixed[:2]
        pexpect = np.abs(pl.f[:2] + ramp * pl.fext0[:2])[pfree].sum()
        assert pl.diag[kr.SUM_UNBALANCED] == pytest.approx(pexpect, rel=1e-12) and pl.diag[kr.N_FREE] == pfree.sum()
    e = run.energy()
    assert e["boundary_work"] > 0 and abs(e["residual"]) < 1e-3 * e["boundary_work"]


def test_confinement_from_a_scene_file(tmp_path):
    from brittle.coupling.scene_file import scene_from_file

    f = tmp_path / "biaxial.toml"
    f.write_text('[packing]\ngenerator = "hex"\nn = 300\nwidth = 0.02\nheight = 0.02\n'
                 '[platens]\nmodel = "none"\n[loading]\ntype = "pressure"\nvalue = 1e6\nconfinement = 5e5\n')
    scene, _ = scene_from_file(f)
    assert scene.confinement == 5e5
    f.write_text(f.read_text().replace("5e5", "-5e5"))
    with pytest.raises(InputError, match="confinement"):
        scene_from_file(f)


def test_top_held_refuses_a_confinement():
    from brittle.lab.compression import build
    from brittle.lab.specimens import UCS_MATERIAL, ucs_pack

    with pytest.raises(InputError, match="top='held' with confinement"):
        build(ucs_pack(200), UCS_MATERIAL, top="held", confinement=1e6)
