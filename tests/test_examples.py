"""The examples/ scripts run at a small size and give numbers an independent route expects
(as scikit-fem's examples' tests): each main() is imported from its file by path and its
key result checked against a closed form, another solver or calibration route, or a range
that follows from the input strengths."""
import importlib.util
import math
from pathlib import Path

import pytest

import brittle as bt

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SCRIPTS = ("calibrate_packing", "uniaxial_compression", "notched_tension", "scene_file", "mohr_coulomb_point")


def load(name):
    """The example script examples/<name>.py as a module (not on sys.path: by its file)."""
    spec = importlib.util.spec_from_file_location(f"brittle_example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", SCRIPTS)
def test_every_example_says_what_it_shows_and_how_to_run_it(name):
    ex = load(name)
    doc = ex.__doc__ or ""
    assert len(doc.splitlines()[0]) > 20, "a first line saying what it shows"
    assert f".venv/bin/python examples/{name}.py" in doc, "the one command that runs it"
    assert callable(ex.main)
    assert "if __name__ == \"__main__\":" in (EXAMPLES / f"{name}.py").read_text()


def test_calibrate_packing_alpha_agrees_with_the_rigid_platen_route(tmp_path):
    """alpha by the example's route (FE steel platens, FE reference continuum) against
    bt.energy_alpha on the same packing (rigid frictionless platens, the closed form):
    different platens and a different reference, one packing, so one alpha within 1 %
    (the steel platens' compliance is outside U_dem: only the interface springs differ).
    The FE reference of the frictionless specimen is in uniform stress: its energy is the
    plane-strain closed form p^2 (1 - nu^2) W H t / (2E), written out here."""
    ex = load("calibrate_packing")
    E, nu, p = 30e9, 0.3, 1e6
    r = ex.main(1000, E=E, nu=nu, pressure=p, elements=2000, out=tmp_path)
    closed = p**2 * (1 - nu**2) * r["width"] * r["height"] * 1.0 / (2 * E)
    assert r["energy_fem"] == pytest.approx(closed, rel=1e-3)
    pack = bt.random_packing(1000, 0.1, 0.1, radius=r["radius"], seed=1)
    rigid = bt.energy_alpha(pack, bt.Material(E=E, nu=nu, rho=2500.0))
    assert r["alpha"] == pytest.approx(rigid, rel=0.01)
    assert abs(r["alpha"] - 1.0) > 0.03  # the packing does need calibrating
    # the calibrated springs store the continuum's energy (the unscaled interface springs'
    # share, < 1 %, is what is left)
    assert r["calibrated_over_fem"] == pytest.approx(1.0, abs=0.01)
    assert r["reaction_bottom"] == pytest.approx(r["applied_force"], rel=1e-6)
    assert (tmp_path / "calibration.json").exists()


def test_uniaxial_compression_modulus_and_peak_follow_from_the_inputs():
    """The springs are calibrated so that the specimen stores the plane-strain continuum's
    energy at a given load, i.e. has its axial stiffness: the stress-strain slope of the
    dynamic run (particle supports, another loading than the static calibration) is
    E/(1 - nu^2) within 5 %. The peak lies between the bond's tensile strength and the
    uniaxial strength of a Mohr-Coulomb continuum with the bond's c and phi,
    2 c cos(phi)/(1 - sin(phi)) = 10.4 MPa (a bonded assembly fails below it: its contacts
    concentrate the stress). The response is near-linear to the peak (brittle): the
    strain at the peak is peak / slope, plus up to 30 % for the breaks before it."""
    ex = load("uniaxial_compression")
    m = ex.MATERIAL
    r = ex.main(1000, strain_rate=0.4)
    assert r["plane_strain_modulus"] == pytest.approx(m.E / (1 - m.nu**2), rel=0.05)
    phi = math.radians(m.friction_angle)
    assert m.tensile_strength < r["peak_stress"] < 2 * m.cohesion * math.cos(phi) / (1 - math.sin(phi))
    assert 0.95 < r["strain_at_peak"] / (r["peak_stress"] / r["plane_strain_modulus"]) < 1.3
    assert r["report_strain"] is not None and r["report_strain"] > r["strain_at_peak"]  # P1 after the peak
    assert r["report_stress"] < r["peak_stress"]
    assert r["energy_residual"] < 0.01


def test_notched_tension_softening_bond_dissipates_the_input_fracture_energy(tmp_path):
    """Softening bond: the ledger's fracture dissipation per broken bond area is the input
    G_f (50 J/m^2) within 5 % (the diffuse softening of bonds beside the crack adds ~2 % at
    r = 80 mm); at G_f = 25 J/m^2 it follows the input. The net section cannot carry more
    than the tensile strength: peak force < sigma_t L t."""
    ex = load("notched_tension")
    r = ex.main(0.08, model="softening", gf=50.0, out=tmp_path)
    assert r["separated"]
    assert r["fracture_energy"] == pytest.approx(50.0, rel=0.05)
    assert r["peak_force"] < ex.material().tensile_strength * ex.LIGAMENT
    assert abs(r["ledger_residual"]) < 1e-3
    assert ex.main(0.08, model="softening", gf=25.0)["fracture_energy"] == pytest.approx(25.0, rel=0.05)
    assert (tmp_path / "curve.csv").read_text().startswith("opening_m,force_N_per_m")


def test_notched_tension_brittle_bond_gives_its_stored_energy_not_gf():
    """Brittle bond (released at sigma_t): each break dissipates what the bond stored,
    U/A = sigma_t^2 r / E in theory (24 J/m^2 at r = 80 mm; the shear spring and unequal
    discs add up to about a half), whatever G_f says."""
    ex = load("notched_tension")
    r = ex.main(0.08, model="brittle", gf=50.0)
    assert r["separated"]
    theory = 3e6**2 * 0.08 / 30e9
    assert 1.0 < r["fracture_energy"] / theory < 2.0
    assert r["fracture_energy"] < 0.8 * 50.0


def test_scene_file_relaxation_reaches_the_static_solution(tmp_path):
    """The TOML scene relaxed dynamically (explicit steps, local damping) against the
    same scene's sparse static solve: the same stored energy (1e-3) and the bottom platen
    carrying the applied p W t (1e-3). A value in the wrong unit in the file is refused."""
    ex = load("scene_file")
    r = ex.main(1000, out=tmp_path, tol=1e-6)
    assert r["unbalanced_force_ratio"] < 1e-6
    assert r["energy_relaxed"] == pytest.approx(r["energy_static"], rel=1e-3)
    assert r["reaction_bottom"] == pytest.approx(1e6 * 0.05 * 1.0, rel=1e-3)
    assert r["applied_force"] == pytest.approx(1e6 * 0.05 * 1.0, rel=1e-12)
    assert abs(r["ledger_residual"]) < 1e-4
    scene = tmp_path / "scene.toml"
    assert "[packing]" in scene.read_text() and (tmp_path / "scene_file.json").exists()
    bad = tmp_path / "bad.toml"
    bad.write_text(scene.read_text().replace("E = 30e9", "E = 30"))
    with pytest.raises(bt.InputError, match=r"\[material\] E=30.0 is outside"):
        bt.scene_from_file(bad)


def test_mohr_coulomb_point_friction_angle_is_the_bonds():
    """A uniaxial and a 4 MPa biaxial test: the envelope through their peaks has the
    bond's friction angle, 30 deg, within 5 deg (the 13 097-disc specimen gives 30.5 deg
    over 5 packings, 29.1-31.6 per packing, docs/results.md; a 2000-disc one scatters
    more)."""
    ex = load("mohr_coulomb_point")
    r = ex.main(2000, confinements=(0.0, 4e6), strain_rate=0.4)
    assert r["friction_angle_deg"] == pytest.approx(ex.MATERIAL.friction_angle, abs=5.0)
    assert r["sigma3"] == [0.0, 4e6]


@pytest.mark.parametrize("name, result, written", [("scene_file", "scene_file.json", ("scene.toml",)),
                                                   ("notched_tension", "notched_tension.json", ("curve.csv",)),
                                                   ("calibrate_packing", "calibration.json", ())])
def test_the_command_runs_at_the_default_size_and_writes_under_the_folder_given(name, result, written, tmp_path,
                                                                                 monkeypatch, capsys):
    """`python examples/<name>.py OUT` (the three quickest, at their default size): the
    result JSON and the other files under OUT, the result printed."""
    import json
    import runpy

    out = tmp_path / "out"
    monkeypatch.setattr("sys.argv", [str(EXAMPLES / f"{name}.py"), str(out)])
    runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name="__main__")
    printed = capsys.readouterr().out
    assert all((out / f).is_file() for f in written)
    data = json.loads((out / result).read_text())
    assert data["particles"] > 1000 and json.loads(printed)["particles"] == data["particles"]
