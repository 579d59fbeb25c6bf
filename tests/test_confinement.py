"""Biaxial tests: the confining pressure on the side faces (Scene.confinement) against the
equal-biaxial closed form of the hexagonal lattice, and the Mohr-Coulomb envelope fit
(cases.envelope) against exact envelopes."""
import math

import numpy as np
import pytest

from brittle.checks import InputError
from brittle.coupling.scene import Pressure, Scene
from brittle.dem import kernels as kr
from brittle.dem import static
from brittle.dem.material import Material
from brittle.dem.measure import affine_strain, hex_interior_window, virial_stress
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
    b = run.dem.bonds
    bonded = np.bincount(np.concatenate([b.i, b.j]), minlength=p.n) >= 2
    touching = (p.x - p.r <= x0 + p.default_gap, p.x + p.r >= x1 - p.default_gap)
    for side, face in zip((left, right), touching):
        assert np.array_equal(side, np.flatnonzero(face & bonded))  # no rattler carries a share
    assert left.size > 10 and right.size > 10
    assert Scene(p, mat, platens=None).build().side_particles is None  # default: no confinement
    with pytest.raises(InputError, match="confinement=-1"):
        Scene(p, mat, platens=None, confinement=-1.0)


def test_biaxial_pressure_on_the_hex_lattice():
    """Top pressure p and confinement p: the interior carries sigma_xx = -p t (the side
    force p H t over the rows' height; 1 % for the lattice's edges) and sigma_yy = the top
    force over the columns' width, and strains by the closed form of both
    (theory-notes: E_2D = 2 sqrt(3) kn (kn + ks)/(3 kn + ks), nu_2D = (kn - ks)/(3 kn + ks))."""
    p = hex_lattice(2000, 0.05, 0.05)
    mat = Material(E=30e9, nu=0.2, thickness=0.01)
    pr = 1e6
    run = Scene(p, mat, platens=None, loading=Pressure(pr), confinement=pr, gap=1e-6 * p.r[0]).build()
    b = run.dem.bonds
    kn, ks = b.kn[0], b.ks[0]
    assert np.allclose(b.kn, kn, rtol=1e-12) and np.allclose(b.ks, ks, rtol=1e-12)
    u = run.solve_static()["u"]
    xl, xh, yl, yh = hex_interior_window(p)
    inner = (p.x > xl) & (p.x < xh) & (p.y > yl) & (p.y < yh)
    strain = affine_strain(p.x[inner], p.y[inner], u[0, inner], u[1, inner])
    _, dn, ds = static.pair_energies(u.T.ravel(), p.x, p.y, b.i, b.j, b.ratio_i, b.kn, b.ks)
    mx, my = 0.5 * (p.x[b.i] + p.x[b.j]), 0.5 * (p.y[b.i] + p.y[b.j])
    m = (mx > xl) & (mx < xh) & (my > yl) & (my < yh)
    stress = virial_stress(p.x, p.y, b.i[m], b.j[m], b.kn[m] * dn[m], b.ks[m] * ds[m], area=(xh - xl) * (yh - yl))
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
    u0 = free.solve_static()["u"]
    _, dn0, ds0 = static.pair_energies(u0.T.ravel(), p.x, p.y, b.i, b.j, b.ratio_i, b.kn, b.ks)
    s0 = virial_stress(p.x, p.y, b.i[m], b.j[m], b.kn[m] * dn0[m], b.ks[m] * ds0[m], area=(xh - xl) * (yh - yl))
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


@pytest.mark.parametrize("phi, c", [(30.0, 3e6), (20.0, 1e6), (45.0, 5e6)])
def test_mohr_coulomb_fit_recovers_an_exact_envelope(phi, c):
    """sigma_1 = 2 c cos(phi)/(1 - sin(phi)) + sigma_3 (1 + sin(phi))/(1 - sin(phi)) gives back phi, c
    and the band angle 45 + phi/2, with zero standard errors."""
    from brittle.lab.envelope import mohr_coulomb_fit

    sp = math.sin(math.radians(phi))
    s3 = np.array([0.0, 1e6, 2e6, 4e6])
    s1 = 2 * c * math.cos(math.radians(phi)) / (1 - sp) + s3 * (1 + sp) / (1 - sp)
    f = mohr_coulomb_fit(s3, s1)
    assert f["friction_angle_deg"] == pytest.approx(phi, abs=1e-9)
    assert f["cohesion"] == pytest.approx(c, rel=1e-9)
    assert f["band_angle_deg"] == pytest.approx(45 + phi / 2, abs=1e-9)
    assert f["N_se"] == pytest.approx(0.0, abs=1e-6) and f["points"] == 4
    with pytest.raises(InputError, match="two different confinements"):
        mohr_coulomb_fit([1e6, 1e6], [5e6, 6e6])
    with pytest.raises(InputError, match="not a Mohr-Coulomb envelope"):
        mohr_coulomb_fit(s3, s1[::-1])
    with pytest.raises(InputError, match="N >= 1"):  # 0 < N < 1: a negative friction angle
        mohr_coulomb_fit([0.0, 1e6], [5e6, 5.5e6])


def test_mohr_coulomb_fit_standard_errors_of_scattered_peaks():
    """On scattered peaks: the least-squares line and its standard errors,
    se(N)^2 = s^2 / sum (x - mean x)^2, se(sigma_c)^2 = s^2 (1/n + mean(x)^2 / sum (x - mean x)^2),
    s^2 = residual sum of squares / (n - 2)."""
    from brittle.lab.envelope import mohr_coulomb_fit

    x = np.array([0.0, 0.0, 1e6, 1e6, 2e6, 4e6, 4e6])
    y = 6e6 + 3.0 * x + np.array([1.0, -2.0, 0.5, 1.5, -1.0, 2.0, -2.0]) * 1e5
    f = mohr_coulomb_fit(x, y)
    sxx = ((x - x.mean()) ** 2).sum()
    N = ((x - x.mean()) * (y - y.mean())).sum() / sxx
    sc = y.mean() - N * x.mean()
    s2 = ((y - sc - N * x) ** 2).sum() / (x.size - 2)
    assert f["N"] == pytest.approx(N, rel=1e-12) and f["sigma_c"] == pytest.approx(sc, rel=1e-12)
    assert f["N_se"] == pytest.approx(math.sqrt(s2 / sxx), rel=1e-9)
    assert f["sigma_c_se"] == pytest.approx(math.sqrt(s2 * (1 / x.size + x.mean() ** 2 / sxx)), rel=1e-9)
    assert mohr_coulomb_fit(x[:2].tolist() + [2e6], y[:2].tolist() + [1.2e7])["N_se"] is not None
    assert mohr_coulomb_fit([0.0, 2e6], [6e6, 1.2e7])["N_se"] is None  # two points: no scatter to measure


def test_envelope_runs_and_fits_every_packing(tmp_path):
    """brittle envelope on a small pack: one run per seed and confinement, sigma_3 = 0 bit for
    bit the uniaxial run, the pooled and per-seed fits of the rows, outputs written."""
    import json

    from brittle.lab.compression import run_ucs
    from brittle.lab.envelope import envelope, mohr_coulomb_fit

    kw = dict(particles=300, strain_rate=0.4, records=200)
    res = envelope([1, 2], [0.0, 2e6], out=tmp_path, **kw)
    rows = res["rows"]
    assert [(r["seed"], r["confinement"]) for r in rows] == [(1, 0.0), (1, 2e6), (2, 0.0), (2, 2e6)]
    assert rows[0]["peak_stress"] == run_ucs(seed=1, progress=False, **kw)["peak_stress"]
    assert all(r["peak_stress"] > q["peak_stress"] for r, q in zip(rows[1::2], rows[0::2]))  # confinement strengthens
    f = mohr_coulomb_fit([r["confinement"] for r in rows], [r["peak_stress"] for r in rows])
    assert res["fit"] == f and res["bond_band_angle_deg"] == 60.0
    assert [p["seed"] for p in res["per_seed_fit"]] == [1, 2]
    assert res["per_seed_fit"][1]["N"] == pytest.approx((rows[3]["peak_stress"] - rows[2]["peak_stress"]) / 2e6,
                                                         rel=1e-9)
    assert all(r["band_to_horizontal_deg"] == min(r["band_angle_deg"], 180 - r["band_angle_deg"]) for r in rows)
    assert all(r["energy_residual"] < 0.01 for r in rows)
    assert json.loads((tmp_path / "envelope.json").read_text())["seeds"] == [1, 2]
    assert json.loads((tmp_path / "envelope_runs.json").read_text()) == json.loads(json.dumps(rows))
    assert (tmp_path / "envelope.png").stat().st_size > 0 and (tmp_path / "seed_2_p2" / "ucs.json").exists()
    with pytest.raises(InputError, match="at least two different confinements"):
        envelope([1], [1e6, 1e6], **kw)


def test_envelope_cli(tmp_path, capsys):
    """brittle envelope --json: the last line has the fit and one row per run; bad input exits 2."""
    import json

    from brittle.cases import cli

    args = ["envelope", "--particles", "300", "--strain-rate", "0.4", "--out", str(tmp_path)]
    assert cli.main(args + ["--confinements", "0", "2e6", "--json"]) == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [r["confinement"] for r in res["rows"]] == [0.0, 2e6] and res["fit"]["points"] == 2
    assert (tmp_path / "envelope.md").exists()
    assert cli.main(args + ["--confinements", "1e6"]) == 2
    assert "at least two different confinements" in capsys.readouterr().err
    assert cli.main(args + ["--confinements", "0", "-1000000"]) == 2
    assert "confinement=-1000000.0" in capsys.readouterr().err
