"""Strain-energy calibration: alpha of a lattice, fits, corrected scene, inputs."""
import math

import numpy as np
import pytest

from brittle.calibration import fits
from brittle.calibration.conditions import condition_specs, heldout_specs, parse_conditions, sweep_specs
from brittle.calibration.elastic import two_parameter
from brittle.calibration.energy import ReferenceCache, calibration_setup, load_bearing, reference_key, solve_scene
from brittle.checks import InputError
from brittle.coupling.scene import Scene
from brittle.dem.material import Material
from brittle.dem.packing import Packing, hex_lattice, sample_radii
from brittle.fem.reference import analytic_energy


def test_hex_lattice_alpha_matches_closed_form(hex_platen_scene):
    """Hex lattice between rigid frictionless platens, load p W t: the lattice carries
    sigma = p W / W_l over its width W_l = columns * a, so U_bonds ~ sigma^2 W_l H_c /
    (2 E_2D) with E_2D = 2 sqrt3 kn (kn + ks) / ((3 kn + ks) t) and H_c the height between
    the face rows; each face disc adds F^2 / (2 kn_i), F = p W t / columns. alpha against the
    plane-strain continuum p^2 (1 - nu^2) W H / (2 E); the free edges' boundary layer makes
    the lattice up to 2 % softer. The affine descriptor: the closed form up to the edge
    columns' missing bonds (< 2 %), non-affinity ~ 0 (only the edge discs are out of balance)."""
    scene = hex_platen_scene
    p, mat, pressure = scene.packing, scene.material, scene.loading.value
    assert (mat.E, mat.nu, pressure) == (30e9, 0.25, 1e6)
    s = solve_scene(scene)
    kn, ks = mat.E, mat.G  # baseline rule, equal radii: E t, G t
    e2d = 2 * math.sqrt(3) * kn * (kn + ks) / (3 * kn + ks)
    cols, a = p.info["columns"], p.info["spacing"]
    h_c = p.y.max() - p.y.min()
    sigma = pressure * p.width / (cols * a)
    u_lattice = sigma**2 * cols * a * h_c / (2 * e2d)
    u_interface = 2 * cols * (pressure * p.width / cols) ** 2 / (2 * 2 * mat.E)
    u_c = analytic_energy(pressure, p.width, p.height, mat.E, mat.nu)
    alpha_closed = (u_lattice + u_interface) / u_c
    assert s["U_interface"] == pytest.approx(u_interface, rel=2e-2)
    assert s["U_interface_estimate"] == pytest.approx(u_interface, rel=1e-9)
    assert alpha_closed <= s["U_dem"] / u_c <= 1.02 * alpha_closed
    assert u_lattice <= s["U_affine"] <= 1.02 * u_lattice
    assert s["U_affine"] <= s["U_bonds"]  # the best affine field bounds the energy from below
    assert s["nonaffinity"] < 1e-3


def test_power_law_and_rival_recover_synthetic_parameters():
    N = np.linspace(4.2, 6.0, 12)
    u = 0.15167
    p = fits.power_law(N, 9.13 * N**-2.55)
    assert (p["a"], p["b"], p["r2"], p["r2_log"]) == pytest.approx((9.13, -2.55, 1.0, 1.0), rel=1e-10)
    al = fits.power_alpha(p, u)
    assert al["alpha_a"] == pytest.approx(9.13 / u)
    # alpha = 1 where the synthetic law itself meets U_fem: 9.13 N^-2.55 = u
    assert 9.13 * al["coordination_at_alpha_1"] ** -2.55 == pytest.approx(u, rel=1e-9)
    rng = np.random.default_rng(0)
    y = u * 2.0 / (N - 3.0) * (1 + 1e-3 * rng.standard_normal(N.size))
    r = fits.rival(N, y, u)
    assert (r["A"], r["N_c"]) == pytest.approx((2.0, 3.0), rel=2e-2)
    assert r["coordination_at_alpha_1"] == pytest.approx(5.0, rel=1e-2)
    assert r["r2"] > 0.999
    assert fits.rival_alpha(r, [5.0])[0] == pytest.approx(1.0, rel=1e-2)


def test_extended_law_recovers_synthetic_parameters():
    # the law by hand at one point: U_aff 0.12, r 0.2, U_i 0.005, U_fem 0.15 and (lambda, mu)
    # (1.03, 0.3): 1 - 1.03 0.2 - 0.3 0.2^2 = 0.782, alpha = (0.12 / 0.782 + 0.005) / 0.15
    assert fits.extended_alpha((1.03, 0.3), 0.12, 0.2, 0.005, 0.15) == pytest.approx((0.12 / 0.782 + 0.005) / 0.15,
                                                                                    rel=1e-12)
    rng = np.random.default_rng(1)
    n = 20
    aff, r, ui = rng.uniform(0.11, 0.16, n), rng.uniform(0.0, 0.3, n), rng.uniform(0.0, 0.01, n)
    u = 0.15
    alpha = fits.extended_alpha((1.03, 0.3), aff, r, ui, u)
    e = fits.extended(aff, r, ui, alpha, u)
    assert (e["lambda"], e["mu"]) == pytest.approx((1.03, 0.3), rel=1e-6)
    assert e["r2"] == pytest.approx(1.0)


def test_fits_refuse_too_few_or_bad_points():
    with pytest.raises(InputError, match="at least 2"):
        fits.power_law([5.0], [0.1])
    with pytest.raises(InputError, match="> 0"):
        fits.power_law([5.0, -1.0], [0.1, 0.2])
    with pytest.raises(InputError, match="at least 3"):
        fits.rival([5.0, 6.0], [0.1, 0.2], 0.15)


@pytest.fixture(scope="module")
def small_pack(dense_pack):
    return load_bearing(dense_pack(200, 0.1, seed=3))


def test_corrected_scene_reproduces_fe_energy(small_pack, tmp_path):
    """k' = alpha k on every particle spring with the packing's own alpha: U_dem' = U_fem
    up to the platens, which are not scaled (a small series share)."""
    scene = calibration_setup(small_pack)
    cache = ReferenceCache(tmp_path)
    key = reference_key(scene, elements=2000)
    fe = cache.get(key)
    assert fe["energy"] == pytest.approx(0.151669, rel=1e-4)
    assert ReferenceCache(tmp_path).known(key)["energy"] == fe["energy"]  # from the JSON file
    base = solve_scene(scene)
    alpha = base["U_dem"] / fe["energy"]
    assert abs(alpha - 1) > 0.03
    scene.calibration = alpha
    corrected = solve_scene(scene, interface_factor=alpha)
    assert corrected["U_dem"] / fe["energy"] - 1 == pytest.approx(0.0, abs=2e-3)
    assert corrected["U_bonds"] == pytest.approx(base["U_bonds"] / alpha, rel=5e-3)


def test_load_bearing_drops_rattlers_danglers_and_islands():
    r = 1e-3
    # a triangle (the network), a disc bonded to one triangle corner only, a lone disc,
    # and a separate bonded pair
    x = np.array([0.0, 2 * r, r, 4 * r, 10 * r, 20 * r, 22 * r]) + 0.03
    y = np.array([0.0, 0.0, math.sqrt(3) * r, 0.0, 10 * r, 10 * r, 10 * r]) + 0.03
    p = Packing(x, y, np.full(7, r), 0.1, 0.1)
    kept = load_bearing(p)
    assert kept.n == 3 and kept.info["removed"] == 4
    assert np.allclose(np.sort(kept.x), np.sort(x[:3]))


def test_two_parameter_calibration_of_a_hex_lattice():
    """nu = 0.2 is reachable: the calibrated ks/kn gives the lattice's closed-form plane-strain
    nu = (kn - ks) / (4 kn) within 0.01 (the finite lattice's edges and platens shift the
    measured one; E's closed form is off by the softer edge columns, ~9 % on 20 columns);
    nu = 0.3 is not (ks >= 0 caps a lattice at 0.25)."""
    p = hex_lattice(400, 0.03, 0.03)
    out = two_parameter(p, Material(E=30e9, nu=0.2, rho=2500.0))
    assert out["reachable"]
    assert out["after"]["nu"] == pytest.approx(0.2, abs=1e-3)
    assert out["after"]["E"] == pytest.approx(30e9, rel=1e-3)
    assert (1 - out["ratio"]) / 4 == pytest.approx(0.2, abs=0.01)
    assert out["ks_factor"] / out["kn_factor"] == pytest.approx(out["ratio"] / (1 / 2.4))  # rho / rho_0
    assert out["before"]["nu"] < 0.16 and out["before"]["E"] > 38e9
    high = two_parameter(p, Material(E=30e9, nu=0.3, rho=2500.0))
    assert not high["reachable"] and high["nu_reachable"][1] < 0.3


def test_shear_calibration_scales_ks_alone_before_the_time_step():
    """Scene.shear_calibration multiplies ks only, on top of `calibration` (kn and ks), when
    the run is built, so that the explicit time step sees the calibrated springs; a factor
    <= 0 is refused by name."""
    p = hex_lattice(120, 0.02, 0.02)
    base = Scene(p, platens=None, calibration=1.5).build()
    soft = Scene(p, platens=None, calibration=1.5, shear_calibration=0.25).build()
    np.testing.assert_array_equal(soft.dem.bonds.kn, base.dem.bonds.kn)
    np.testing.assert_allclose(soft.dem.bonds.ks, 0.25 * base.dem.bonds.ks, rtol=1e-15)
    assert soft.dem.dt_crit > 1.1 * base.dem.dt_crit  # seen at build: the softer shear springs allow a larger step
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(InputError, match="shear_calibration"):
            Scene(p, platens=None, shear_calibration=bad)


@pytest.mark.parametrize("bad", ["0", "6", "x", "", " , ", "1,7", "2.5", "-1"])
def test_invalid_conditions_are_refused(bad):
    with pytest.raises(InputError, match="conditions=.*allowed"):
        parse_conditions(bad)


def test_condition_tables_follow_the_paper():
    counts = {c: len(condition_specs(c)) for c in (1, 2, 3, 4, 5)}
    assert counts == {1: 12, 2: 6, 3: 6, 4: 6, 5: 6}
    c1 = condition_specs(1)
    assert (c1[0].n, c1[-1].n) == (200, 50_000)
    assert all(math.isclose(s.n * math.pi * s.radius**2, 0.01) for s in c1)
    c5 = condition_specs(5)
    assert [s.std for s in c5][-1] == pytest.approx(0.35e-3)
    assert c5[-1].n == round(0.01 / (math.pi * (0.7e-3**2 + 0.35e-3**2)))
    assert parse_conditions("3, 1,3") == [3, 1]
    assert len(sweep_specs([1, 2, 3, 4, 5], heldout=False)) == 36
    keys = [s.key for s in sweep_specs([1, 2, 3, 4, 5]) + heldout_specs()]
    assert len(set(keys)) == 36 + len(heldout_specs())
    widest = condition_specs(5)[-1]  # uniform on [0.094, 1.306] mm: sample_radii accepts it
    r = sample_radii(widest.n, widest.radius, widest.std, seed=1)
    assert r.min() >= 0.7e-3 - math.sqrt(3) * 0.35e-3 and r.max() <= 0.7e-3 + math.sqrt(3) * 0.35e-3
