"""The uniaxial case end to end on a small pack (cases.ucs): P1 is after the peak and has a
crack that cuts the specimen; the summary carries what docs/results.md reports."""
import pytest

from brittle.lab.compression import run_ucs


@pytest.mark.parametrize("top", ["free", "held"])
def test_small_ucs_reports_p1_after_the_peak(top):
    r = run_ucs(particles=400, strain_rate=0.4, progress=False, top=top)
    assert r["report_strain"] is not None and r["report_strain"] > r["strain_at_peak"]
    assert r["report_stress"] < r["peak_stress"]
    assert r["cut"] is True
    assert r["fracture_degree"] > r["fracture_degree_at_peak"] >= 0.0
    assert r["fracture_degree"] == pytest.approx(r["fracture_degree_tensile"] + r["fracture_degree_shear"])
    assert 0.0 <= r["band_angle_deg"] < 180.0 and 0.0 <= r["angle_to_mohr_coulomb_deg"] <= 60.0
    # the direction (largest cluster's covariance axis) and its distance to 60 / 120 deg
    a = r["crack_angle_deg"]
    assert r["direction_to_mohr_coulomb_deg"] == pytest.approx(min(abs(a - 60.0), abs(a - 120.0)), abs=1e-12)
    assert r["energy_residual"] < 0.01
    assert r["top"] == top and r["records"] == 600
    # plane strain: the slopes are E/(1 - nu^2) and nu/(1 - nu); reported E, nu are the material's
    ratio, nu = r["lateral_strain_ratio"], r["poisson_ratio"]
    assert nu == pytest.approx(ratio / (1 + ratio), rel=1e-12) and 0.0 < nu < 0.5
    assert r["youngs_modulus"] == pytest.approx((1 - nu**2) * r["plane_strain_modulus"], rel=1e-12)
    assert r["mohr_coulomb_angle_deg"] == 60.0  # 45 + phi/2, phi = 30 deg


def test_top_held_needs_the_particle_supports():
    from brittle.checks import InputError
    from brittle.lab.compression import build
    from brittle.lab.specimens import UCS_MATERIAL, ucs_pack

    with pytest.raises(InputError, match="top='held'.*platens='none'"):
        build(ucs_pack(200), UCS_MATERIAL, platens="steel", top="held")


@pytest.mark.parametrize("safety", ["0", "1.5", "nan"])
def test_cli_refuses_a_time_step_safety_outside_0_1(safety, tmp_path, capsys):
    from brittle.cases import cli

    assert cli.main(["ucs", "--particles", "200", "--safety", safety, "--out", str(tmp_path)]) == 2
    assert f"safety={float(safety)}" in capsys.readouterr().err


def test_cli_refuses_platen_friction_without_platens(tmp_path, capsys):
    from brittle.cases import cli

    assert cli.main(["ucs", "--particles", "200", "--platen-friction", "0.5", "--out", str(tmp_path)]) == 2
    assert "platen_friction=0.5 applies to steel platens only" in capsys.readouterr().err


def test_analyse_bisects_p1_to_the_break(tmp_path):
    from brittle.lab.compression import analyse

    r = run_ucs(particles=400, strain_rate=0.4, progress=False, out=tmp_path, frames=1)
    a = analyse(tmp_path, widths=(2,))
    rec, brk = a["p1_record"], a["p1_break"]
    assert rec["strain"] == pytest.approx(r["report_strain"], rel=1e-9)
    assert rec["fracture_degree"] == pytest.approx(r["fracture_degree"], rel=1e-9)
    assert brk["step"] <= rec["step"] and brk["fracture_degree"] <= rec["fracture_degree"]
    assert rec["band_angle_deg"]["2d"] == r["band_angle_deg"]


@pytest.mark.parametrize("platens", ["none", "steel"])
def test_hold_stops_the_top_until_calm_and_resumes(platens):
    """hold_until_calm: the driven top does not move while held, the hold ends calm (no
    break over the last check interval, unbalanced-force ratio below calm), and the
    loading resumes at the velocity it had; nothing to hold without new breaks."""
    import numpy as np

    from brittle.lab.compression import Probe, build, hold_until_calm, wave_transit_steps
    from brittle.lab.specimens import UCS_MATERIAL, ucs_pack

    pack = ucs_pack(400)
    run = build(pack, UCS_MATERIAL, platens=platens, strain_rate=0.4)
    probe, v = Probe(run), run.top_velocity
    check = wave_transit_steps(run, pack.width)
    assert hold_until_calm(run, 0, check, 1e-3, 50) == (0, 0, True)
    while run.dem.breaks().bond.size == 0:
        run.run(check)
    strain = probe.strain()
    top = run.dem.q[1, run.top_particles].copy() if platens == "none" else run.pl.q[1, run.pl.top_face_nodes].copy()
    held, n, settled = hold_until_calm(run, 0, check, 1e-3, 200)
    now = run.dem.q[1, run.top_particles] if platens == "none" else run.pl.q[1, run.pl.top_face_nodes]
    assert held >= check and settled and n == run.dem.breaks().bond.size > 0
    assert run.unbalanced_force_ratio() < 1e-3
    assert np.array_equal(now, top)  # the held top discs (platen face) stood still
    assert run.top_velocity == v < 0.0
    run.run(check)
    assert probe.strain() > strain  # loading again


def test_ensemble_statistics_and_rate_check_over_seeds(tmp_path):
    """brittle ucs --seeds: one row per seed as a single run gives it, their statistics, and
    the quasi-static check per seed and of the mean peak; refused for repeated seeds."""
    import json

    import numpy as np

    from brittle.checks import InputError
    from brittle.lab.ensembles import ensemble, over_packings, over_packings_line

    kw = dict(particles=300, strain_rate=0.4, records=200)
    e = ensemble([1, 2], check_rate=True, out=tmp_path, **kw)
    single = run_ucs(seed=2, progress=False, **kw)
    assert [r["seed"] for r in e["rows"]] == [1, 2]
    assert e["rows"][1]["peak_stress"] == single["peak_stress"]  # the same run, bit for bit
    peaks = np.array([r["peak_stress"] for r in e["rows"]])
    assert e["peak_stress_mean"] == pytest.approx(peaks.mean(), rel=1e-15)
    assert e["peak_stress_sd"] == pytest.approx(peaks.std(ddof=1), rel=1e-12)
    rc = e["rate_check"]
    half = np.array(rc["peak_stress"])
    assert rc["strain_rate"] == 0.2
    assert rc["peak_change"] == pytest.approx((half / peaks - 1).tolist(), rel=1e-12)
    assert rc["mean_peak_change"] == pytest.approx(half.mean() / peaks.mean() - 1, rel=1e-12)
    for key, count in (("angle_to_mohr_coulomb_deg", "band_within_10_deg"),
                       ("direction_to_mohr_coulomb_deg", "direction_within_10_deg")):
        assert e[count] == sum(r[key] is not None and r[key] <= 10.0 for r in e["rows"] if r["report_strain"])
    assert e["rows"][1]["crack_angle_deg"] == single["crack_angle_deg"]
    for name, key in (("band", "band_angle_deg"), ("direction", "crack_angle_deg")):
        assert e[f"{name}_over_packings"] == over_packings([[r] for r in e["rows"]], key, 60.0)
    assert json.loads((tmp_path / "ensemble.json").read_text())["seeds"] == [1, 2]
    md = (tmp_path / "ensemble.md").read_text()
    assert (tmp_path / "seed_1" / "ucs.json").exists() and md.count("\n") == 12
    assert md.endswith(over_packings_line("Band", e["band_over_packings"]) + "\n"
                       + over_packings_line("Direction", e["direction_over_packings"]) + "\n")
    # the VTK series has a frame at the report point P1 and at the last record
    import re

    times = [float(t) for t in re.findall(r'timestep="([^"]+)"', (tmp_path / "seed_1" / "vtk" / "particles.pvd").read_text())]
    series = np.genfromtxt(tmp_path / "seed_1" / "ucs_series.csv", delimiter=",", names=True)
    p1 = series["time"][np.argmin(np.abs(series["strain"] - e["rows"][0]["report_strain"]))]
    assert min(abs(t - p1) for t in times) <= 1e-9 * p1 and times[-1] == pytest.approx(series["time"][-1], rel=1e-9)
    with pytest.raises(InputError, match="distinct"):
        ensemble([1, 1], **kw)


def test_an_angle_over_packings_averages_each_packing_then_the_packings():
    """over_packings: per packing the mean of its replicas' angles to the horizontal
    (a band at 108.5 deg is 71.5 deg to it), runs without P1 or without the angle left out;
    over packings the mean of the means, its standard error and its distance to theta."""
    from brittle.lab.ensembles import over_packings

    def row(angle, p1=2e-4):
        return {"band_angle_deg": angle, "report_strain": p1}

    o = over_packings([[row(108.5), row(67.0)], [row(66.5), row(30.0, p1=None), row(None)], [row(None)]],
                      "band_angle_deg", 60.0)
    assert o["per_seed"] == [pytest.approx(69.25, abs=1e-12), 66.5, None]
    assert o["packings"] == 2
    assert o["mean"] == pytest.approx(67.875, abs=1e-12)
    assert o["se"] == pytest.approx(2.75 / 2, abs=1e-12)  # s = 2.75/sqrt(2) over two packings, over sqrt(2)
    assert o["to_mohr_coulomb_deg"] == pytest.approx(7.875, abs=1e-12)
    assert o["packings_within_10_deg"] == 2
    one = over_packings([[row(120.0), row(60.0)]], "band_angle_deg", 60.0)
    assert (one["mean"], one["se"], one["to_mohr_coulomb_deg"]) == (60.0, None, 0.0)  # a band and its mirror
    assert over_packings([[row(None)]], "band_angle_deg", 60.0)["mean"] is None


def test_the_ensemble_groups_the_replicas_of_each_packing(tmp_path, monkeypatch):
    """ensemble: the band and direction over packings take each seed's own replicas (runs
    made up here, so that the answer is known: seed 5 at 108.5 and 113 deg, seed 7 at 66
    and 75 deg, i.e. 69.25 and 70.5 deg to the horizontal), theta from the runs, and
    ensemble.md ends with their lines."""
    import brittle.lab.ensembles as ucs

    band = {(5, 0): 108.5, (5, 1): 113.0, (7, 0): 66.0, (7, 1): 75.0}

    def fake(func, cases, workers, scheduler, weights, desc):
        return [{"seed": c["seed"], "replica": c["replica"], "safety": c["safety"], "stiffness": "energy",
                 "peak_stress": 6e6 + c["replica"], "strain_at_peak": 2e-4, "report_strain": 2.1e-4,
                 "fracture_degree": 0.05, "band_angle_deg": band[c["seed"], c["replica"]],
                 "angle_to_mohr_coulomb_deg": 0.0, "crack_angle_deg": 180.0 - band[c["seed"], c["replica"]],
                 "direction_to_mohr_coulomb_deg": 0.0, "energy_residual": 0.0, "strain_rate": c["strain_rate"],
                 "mohr_coulomb_angle_deg": 62.0, "wall_time": 1.0} for c in cases]

    monkeypatch.setattr(ucs, "sweep", fake)
    e = ucs.ensemble([5, 7], replicas=2, out=tmp_path)
    for name in ("band", "direction"):  # the direction here is the band's mirror: the same to the horizontal
        o = e[f"{name}_over_packings"]
        assert o["per_seed"] == [pytest.approx(69.25, abs=1e-12), pytest.approx(70.5, abs=1e-12)]
        assert o["mean"] == pytest.approx(69.875, abs=1e-12)
        assert o["to_mohr_coulomb_deg"] == pytest.approx(7.875, abs=1e-12)  # theta 62 from the runs
        assert o["packings_within_10_deg"] == 2
    md = (tmp_path / "ensemble.md").read_text().splitlines()
    assert md[-2] == ("Band to the horizontal over 2 packings: 69.9° ± 0.6° (s.e.), 7.9° from Mohr-Coulomb; "
                      "2 packing means within 10°.")
    assert md[-1].startswith("Direction to the horizontal over 2 packings: 69.9°")


def test_replicas_sample_one_packing_at_time_steps_a_user_can_type(tmp_path):
    """brittle ucs --replicas: replica k runs at safety (1 - 5e-4 k), bit for bit the single
    run at that --safety; the rate check compares the replica means, with the standard
    error of the change from both rates' scatter; bad counts are refused."""
    import math

    import numpy as np

    from brittle.checks import InputError
    from brittle.lab.ensembles import ensemble, replica_safety

    assert [replica_safety(0.8, k) for k in range(4)] == [0.8, 0.7996, 0.7992, 0.7988]
    kw = dict(particles=300, strain_rate=0.4, records=200)
    e = ensemble([1], replicas=2, check_rate=True, out=tmp_path, **kw)
    assert [(r["seed"], r["replica"], r["safety"]) for r in e["rows"]] == [(1, 0, 0.8), (1, 1, 0.7996)]
    assert e["rows"][1]["peak_stress"] == run_ucs(safety=0.7996, progress=False, **kw)["peak_stress"]
    a = np.array([r["peak_stress"] for r in e["rows"]])
    b = np.array(e["rate_check"]["peak_stress"])
    assert e["per_seed"][0]["peak_stress_mean"] == pytest.approx(a.mean(), rel=1e-15)
    assert e["per_seed"][0]["peak_stress_se"] == pytest.approx(a.std(ddof=1) / math.sqrt(2), rel=1e-12)
    change = b.mean() / a.mean() - 1
    assert e["rate_check"]["peak_change"] == pytest.approx([change], rel=1e-12)
    se = (1 + change) * math.hypot(a.std(ddof=1) / math.sqrt(2) / a.mean(), b.std(ddof=1) / math.sqrt(2) / b.mean())
    assert e["rate_check"]["peak_change_se"] == pytest.approx([se], rel=1e-12)
    for bad, match in ((0, "replicas=0"), (101, "replicas=101")):
        with pytest.raises(InputError, match=match):
            ensemble([1], replicas=bad, **kw)


def test_two_parameter_stiffness_sets_the_poisson_ratio():
    """--stiffness two-parameter: ks/kn from calibration.elastic for the material's nu, one
    factor for E; the uniaxial run then shows nu near 0.22 (its lateral strain ratio; the
    energy rule gives about 0.16) and E near 30 GPa; a nu the springs cannot reach is
    refused with the reachable range."""
    import dataclasses

    from brittle.checks import InputError
    from brittle.lab.compression import stiffness_factors
    from brittle.lab.specimens import UCS_MATERIAL, ucs_pack

    r = run_ucs(particles=1500, strain_rate=0.4, progress=False, stiffness="two-parameter")
    assert r["stiffness"] == "two-parameter" and 0.0 < r["shear_calibration"] < 1.0
    assert r["poisson_ratio"] == pytest.approx(0.22, abs=0.02)
    assert r["youngs_modulus"] == pytest.approx(30e9, rel=0.05)
    pack = ucs_pack(1500, 1)
    with pytest.raises(InputError, match=r"nu=0.45 is outside the .* this packing's springs reach"):
        stiffness_factors(pack, dataclasses.replace(UCS_MATERIAL, nu=0.45), "two-parameter")
    with pytest.raises(InputError, match="stiffness"):
        stiffness_factors(pack, UCS_MATERIAL, "paper")
