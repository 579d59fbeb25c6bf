"""The uniaxial case end to end on a small pack (brittle.lab.compression): P1 is after the peak and has a
crack that cuts the specimen; the summary carries what docs/results.md reports."""
import pytest

from brittle.lab.compression import run_ucs


@pytest.mark.parametrize("top", ["free", "held"])
def test_small_ucs_reports_p1_after_the_peak(top):
    r = run_ucs(particles=400, strain_rate=0.4, progress=False, top=top)
    assert r["report_strain"] is not None and r["report_strain"] > r["strain_at_peak"]
    assert r["report_stress"] < r["peak_stress"]
    assert r["cut"] is True
    # micro-cracks before the peak (the peak is not the first break), more of them at P1
    assert r["fracture_degree"] > r["fracture_degree_at_peak"] > 0.0
    # the band (strongest straight band of breaks) and the crack direction (largest
    # cluster's covariance axis), each to the nearer of the Mohr-Coulomb plane at 60 deg and
    # its mirror at 120 deg: holds only for angles reported in [0, 180)
    for angle, to_mc in (("band_angle_deg", "angle_to_mohr_coulomb_deg"),
                         ("crack_angle_deg", "direction_to_mohr_coulomb_deg")):
        a = r[angle]
        assert r[to_mc] == pytest.approx(min(abs(a - 60.0), abs(a - 120.0)), abs=1e-12)
    assert r["energy_residual"] < 0.01
    assert r["top"] == top and r["records"] == 600
    # reported E, nu are the material's: plane-strain Hooke's law under uniaxial stress gives
    # back the measured slopes, sigma/eps_yy = E/(1 - nu^2) and -eps_xx/eps_yy = nu/(1 - nu)
    E, nu = r["youngs_modulus"], r["poisson_ratio"]
    assert r["plane_strain_modulus"] == pytest.approx(E / (1 - nu**2), rel=1e-12)
    assert r["lateral_strain_ratio"] == pytest.approx(nu / (1 - nu), rel=1e-12) and 0.0 < nu < 0.5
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
    """analyse: P1 again from the run's files; and the fracture degree at P1 split by mode,
    from the break record written at P1 (breaks.csv) over the bond area of the packing's
    bonds installed afresh, against the run's tensile and shear fracture degrees."""
    import numpy as np

    from brittle.dem.bonds import install_bonds
    from brittle.lab.compression import analyse
    from brittle.lab.specimens import UCS_MATERIAL, ucs_pack

    r = run_ucs(particles=400, strain_rate=0.4, progress=False, out=tmp_path, frames=1)
    a = analyse(tmp_path, widths=(2,))
    rec, brk = a["p1_record"], a["p1_break"]
    assert rec["strain"] == pytest.approx(r["report_strain"], rel=1e-9)
    assert rec["fracture_degree"] == pytest.approx(r["fracture_degree"], rel=1e-9)
    assert brk["step"] <= rec["step"] and brk["fracture_degree"] <= rec["fracture_degree"]
    assert rec["band_angle_deg"]["2d"] == r["band_angle_deg"]
    p1 = np.genfromtxt(tmp_path / "breaks.csv", delimiter=",", names=True)
    pack = ucs_pack(400)
    total = install_bonds(pack.x, pack.y, pack.r, pack.default_gap, UCS_MATERIAL.thickness).area.sum()
    assert p1.size == r["n_breaks"]
    for mode, key in ((1, "fracture_degree_tensile"), (2, "fracture_degree_shear")):
        share = p1["area"][p1["mode"] == mode].sum() / total
        assert share > 0.0 and r[key] == pytest.approx(share, rel=1e-9)
    assert r["fracture_degree"] == pytest.approx(p1["area"].sum() / total, rel=1e-9)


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


def test_ensemble_statistics_and_rate_check_over_seeds(tmp_path, small_ucs):
    """brittle ucs --seeds: one row per seed as a single run gives it, their statistics, and
    the quasi-static check per seed and of the mean peak; refused for repeated seeds. Two
    seeds, one replica each: the statistics in closed form (mean (a + b)/2, standard
    deviation |a - b|/sqrt(2), standard error of two means |a - b|/2), the half-rate peak
    bit for bit a single run at that rate."""
    import json
    import math

    import numpy as np

    from brittle.checks import InputError
    from brittle.lab.ensembles import ensemble, over_packings_line

    kw = small_ucs
    e = ensemble([1, 2], check_rate=True, out=tmp_path, **kw)
    single = run_ucs(seed=2, progress=False, **kw)
    half_single = run_ucs(seed=2, progress=False, **dict(kw, strain_rate=0.2))
    assert [r["seed"] for r in e["rows"]] == [1, 2]
    assert e["rows"][1]["peak_stress"] == single["peak_stress"]  # the same run, bit for bit
    p1, p2 = (r["peak_stress"] for r in e["rows"])
    assert p1 != p2
    assert e["peak_stress_mean"] == pytest.approx((p1 + p2) / 2, rel=1e-15)
    assert e["peak_stress_sd"] == pytest.approx(abs(p1 - p2) / math.sqrt(2), rel=1e-12)
    rc = e["rate_check"]
    h1, h2 = rc["peak_stress"]
    assert rc["strain_rate"] == 0.2
    assert h2 == half_single["peak_stress"]  # the run at half the rate, bit for bit
    assert rc["peak_change"] == pytest.approx([h1 / p1 - 1, half_single["peak_stress"] / single["peak_stress"] - 1],
                                              rel=1e-12)
    assert rc["mean_peak_change"] == pytest.approx((h1 + h2) / (p1 + p2) - 1, rel=1e-12)
    assert e["runs_with_p1"] == 2  # both runs reach P1 (counts over P1: see the synthetic-run test)
    assert e["rows"][1]["crack_angle_deg"] == single["crack_angle_deg"]
    # one replica per packing: each packing's angle to the horizontal is its run's, min(a, 180 - a)
    for name, key in (("band", "band_angle_deg"), ("direction", "crack_angle_deg")):
        o = e[f"{name}_over_packings"]
        x1, x2 = (min(r[key], 180.0 - r[key]) for r in e["rows"])
        assert o["per_seed"] == [pytest.approx(x1, abs=1e-12), pytest.approx(x2, abs=1e-12)] and o["packings"] == 2
        assert o["mean"] == pytest.approx((x1 + x2) / 2, abs=1e-12)
        assert o["se"] == pytest.approx(abs(x1 - x2) / 2, abs=1e-12)
        assert o["to_mohr_coulomb_deg"] == pytest.approx(abs((x1 + x2) / 2 - 60.0), abs=1e-12)
    assert json.loads((tmp_path / "ensemble.json").read_text())["seeds"] == [1, 2]
    md = (tmp_path / "ensemble.md").read_text()
    assert (tmp_path / "seed_1" / "ucs.json").exists() and md.count("\n") == 12
    assert md.endswith(over_packings_line("Band", e["band_over_packings"]) + "\n"
                       + over_packings_line("Direction", e["direction_over_packings"]) + "\n")
    # the VTK series has a frame at the report point P1 and at the last record
    import re

    pvd = (tmp_path / "seed_1" / "vtk" / "particles.pvd").read_text()
    times = [float(t) for t in re.findall(r'timestep="([^"]+)"', pvd)]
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

    def fake(func, cases, workers, scheduler=None, weights=None, desc=None, **kw):  # brittle.sweep.sweep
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


def test_ensemble_statistics_of_runs_whose_answer_is_known(monkeypatch):
    """ensemble on runs made up here (seeds 5 and 7, two replicas each, and each again at
    half the rate): the peak's mean and standard deviation over all runs, per seed the
    replica mean and its standard error, the change at half the rate with its standard
    error, the runs within 10 deg of Mohr-Coulomb among those that reached P1 (replica 1 of
    seed 7 has an angle of 1 deg but no P1) and their mean fracture degree, all by hand."""
    import math

    import brittle.lab.ensembles as ens

    rate = 0.4
    peak = {(5, 0, rate): 6.0e6, (5, 1, rate): 6.2e6, (7, 0, rate): 5.0e6, (7, 1, rate): 5.0e6,
            (5, 0, rate / 2): 6.1e6, (5, 1, rate / 2): 6.5e6, (7, 0, rate / 2): 5.05e6, (7, 1, rate / 2): 5.05e6}
    band_to_mc = {(5, 0): 3.0, (5, 1): 12.0, (7, 0): 10.0, (7, 1): 1.0}
    direction_to_mc = {(5, 0): 11.0, (5, 1): 0.5, (7, 0): None, (7, 1): 2.0}
    degree = {(5, 0): 0.04, (5, 1): 0.05, (7, 0): 0.06, (7, 1): 0.5}

    def fake(func, cases, workers, scheduler=None, weights=None, desc=None, **kw):  # brittle.sweep.sweep
        rows = []
        for c in cases:
            k = c["seed"], c["replica"]
            rows.append({"seed": c["seed"], "replica": c["replica"], "safety": c["safety"], "stiffness": "energy",
                         "peak_stress": peak[k + (c["strain_rate"],)], "strain_at_peak": 2e-4,
                         "report_strain": None if k == (7, 1) else 2.1e-4, "fracture_degree": degree[k],
                         "band_angle_deg": 60.0, "angle_to_mohr_coulomb_deg": band_to_mc[k], "crack_angle_deg": 60.0,
                         "direction_to_mohr_coulomb_deg": direction_to_mc[k], "energy_residual": 0.0,
                         "strain_rate": c["strain_rate"], "mohr_coulomb_angle_deg": 60.0, "wall_time": 1.0})
        return rows

    monkeypatch.setattr(ens, "sweep", fake)
    e = ens.ensemble([5, 7], replicas=2, strain_rate=rate, check_rate=True)
    assert e["peak_stress_mean"] == pytest.approx(5.55e6, rel=1e-12)  # 22.2 MPa / 4
    assert e["peak_stress_sd"] == pytest.approx(math.sqrt(0.41) * 1e6, rel=1e-12)  # (0.45^2 + 0.65^2 + 2 0.55^2)/3
    assert [p["seed"] for p in e["per_seed"]] == [5, 7]
    assert e["per_seed"][0]["peak_stress_mean"] == pytest.approx(6.1e6, rel=1e-12)
    assert e["per_seed"][0]["peak_stress_se"] == pytest.approx(0.1e6, rel=1e-9)
    assert e["per_seed"][1]["peak_stress_mean"] == 5.0e6 and e["per_seed"][1]["peak_stress_se"] == 0.0
    rc = e["rate_check"]
    assert rc["strain_rate"] == pytest.approx(0.2, rel=1e-15)
    assert rc["peak_change"] == pytest.approx([6.3 / 6.1 - 1, 0.01], rel=1e-9)  # replica means 6.3 and 5.05 MPa
    # (mean_b / mean_a) hypot(se_a / mean_a, se_b / mean_b): s.e. 0.1 and 0.2 MPa for seed 5, none for seed 7
    se = 6.3 / 6.1 * math.hypot(0.1 / 6.1, 0.2 / 6.3)
    assert rc["peak_change_se"] == pytest.approx([se, 0.0], rel=1e-9, abs=1e-15)
    assert rc["within_2_percent"] == 1
    assert rc["mean_peak_change"] == pytest.approx(22.7 / 22.2 - 1, rel=1e-9)
    assert e["runs_with_p1"] == 3
    assert e["band_within_10_deg"] == 2  # 3 and 10 deg; 12 deg is out, 1 deg has no P1
    assert e["direction_within_10_deg"] == 1  # 0.5 deg; 11 deg is out, one has no direction, 2 deg no P1
    assert e["fracture_degree_mean"] == pytest.approx(0.05, rel=1e-12)  # of the three runs at P1


def test_replicas_sample_one_packing_at_time_steps_a_user_can_type(tmp_path, small_ucs):
    """brittle ucs --replicas: replica k runs at safety (1 - 5e-4 k), bit for bit the single
    run at that --safety; the rate check compares the replica means, with the standard
    error of the change from both rates' scatter; bad counts are refused. Two replicas: the
    mean (a + b)/2 and its standard error |a - b|/2 in closed form, so that the relative
    standard errors are |a1 - a2|/(a1 + a2)."""
    import math

    from brittle.checks import InputError
    from brittle.lab.ensembles import ensemble, replica_safety

    assert [replica_safety(0.8, k) for k in range(4)] == [0.8, 0.7996, 0.7992, 0.7988]
    kw = small_ucs
    e = ensemble([1], replicas=2, check_rate=True, out=tmp_path, **kw)
    assert [(r["seed"], r["replica"], r["safety"]) for r in e["rows"]] == [(1, 0, 0.8), (1, 1, 0.7996)]
    assert e["rows"][1]["peak_stress"] == run_ucs(safety=0.7996, progress=False, **kw)["peak_stress"]
    a1, a2 = (r["peak_stress"] for r in e["rows"])
    b1, b2 = e["rate_check"]["peak_stress"]
    assert a1 != a2 and b1 != b2  # the replicas scatter at both rates
    assert e["per_seed"][0]["peak_stress_mean"] == pytest.approx((a1 + a2) / 2, rel=1e-15)
    assert e["per_seed"][0]["peak_stress_se"] == pytest.approx(abs(a1 - a2) / 2, rel=1e-12)
    ratio = (b1 + b2) / (a1 + a2)
    assert e["rate_check"]["peak_change"] == pytest.approx([ratio - 1], rel=1e-12)
    se = ratio * math.hypot(abs(a1 - a2) / (a1 + a2), abs(b1 - b2) / (b1 + b2))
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


def test_a_loading_far_from_quasi_static_is_warned_of_or_refused():
    from brittle.checks import BrittleWarning, InputError
    from brittle.lab.compression import check_transits
    from brittle.lab.specimens import UCS_MATERIAL

    assert check_transits(1.2e-3, 0.025, 0.1, UCS_MATERIAL) == pytest.approx(1.2e-3 * 3464.1 / 0.0025, rel=1e-3)
    with pytest.warns(BrittleWarning, match=r"strain_rate=25 1/s .* in 1.66 wave transits .* fewer than 20"):
        check_transits(1.2e-3, 25.0, 0.1, UCS_MATERIAL)
    with pytest.raises(InputError, match=r"0.0166 wave transits.*not a quasi-static test"):
        check_transits(1.2e-3, 2500.0, 0.1, UCS_MATERIAL)
