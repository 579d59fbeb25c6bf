"""The Mohr-Coulomb envelope of biaxial runs (lab.envelope): the fit against exact
envelopes and another regression, and `brittle envelope` on a small pack."""
import math

import numpy as np
import pytest

from brittle.checks import InputError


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
    s^2 = residual sum of squares / (n - 2): against another implementation of the same
    regression, scipy.stats.linregress (slope, intercept and both standard errors)."""
    from scipy.stats import linregress

    from brittle.lab.envelope import mohr_coulomb_fit

    x = np.array([0.0, 0.0, 1e6, 1e6, 2e6, 4e6, 4e6])
    y = 6e6 + 3.0 * x + np.array([1.0, -2.0, 0.5, 1.5, -1.0, 2.0, -2.0]) * 1e5
    f = mohr_coulomb_fit(x, y)
    ref = linregress(x, y)
    assert f["N"] == pytest.approx(ref.slope, rel=1e-12) and f["sigma_c"] == pytest.approx(ref.intercept, rel=1e-12)
    assert f["N_se"] == pytest.approx(ref.stderr, rel=1e-9)
    assert f["sigma_c_se"] == pytest.approx(ref.intercept_stderr, rel=1e-9)
    assert mohr_coulomb_fit(x[:2].tolist() + [2e6], y[:2].tolist() + [1.2e7])["N_se"] is not None
    assert mohr_coulomb_fit([0.0, 2e6], [6e6, 1.2e7])["N_se"] is None  # two points: no scatter to measure


def test_envelope_runs_and_fits_every_packing(tmp_path, small_ucs):
    """brittle envelope on a small pack: one run per seed and confinement, sigma_3 = 0 bit for
    bit the uniaxial run, the pooled and per-seed fits of the rows, outputs written. Two
    confinements, two runs at each: the least-squares line goes through the two mean peaks,
    N = (mean y(2 MPa) - mean y(0))/2 MPa, sigma_c = mean y(0); with d0, d2 the differences
    between the seeds at each confinement, s^2 = (d0^2 + d2^2)/4, so se(N) = sqrt(d0^2 +
    d2^2)/(4 MPa) and se(sigma_c) = sqrt(d0^2 + d2^2)/(2 sqrt 2); phi and c give back N and
    sigma_c through the Mohr-Coulomb envelope (sigma_c = 2 c cos(phi)/(1 - sin(phi)),
    N = (1 + sin(phi))/(1 - sin(phi)))."""
    import json

    from brittle.lab.compression import run_ucs
    from brittle.lab.envelope import envelope

    kw = small_ucs
    res = envelope([1, 2], [0.0, 2e6], out=tmp_path, **kw)
    rows = res["rows"]
    assert [(r["seed"], r["confinement"]) for r in rows] == [(1, 0.0), (1, 2e6), (2, 0.0), (2, 2e6)]
    assert rows[0]["peak_stress"] == run_ucs(seed=1, progress=False, **kw)["peak_stress"]
    assert all(r["peak_stress"] > q["peak_stress"] for r, q in zip(rows[1::2], rows[0::2]))  # confinement strengthens
    (a0, a2), (b0, b2) = [[r["peak_stress"] for r in rows if r["seed"] == s] for s in (1, 2)]
    f = res["fit"]
    N, sc = ((a2 + b2) / 2 - (a0 + b0) / 2) / 2e6, (a0 + b0) / 2
    assert f["N"] == pytest.approx(N, rel=1e-9) and f["sigma_c"] == pytest.approx(sc, rel=1e-9)
    assert f["points"] == 4
    d = math.hypot(a0 - b0, a2 - b2)
    assert f["N_se"] == pytest.approx(d / 4e6, rel=1e-9)
    assert f["sigma_c_se"] == pytest.approx(d / (2 * math.sqrt(2)), rel=1e-9)
    sp, cp = math.sin(math.radians(f["friction_angle_deg"])), math.cos(math.radians(f["friction_angle_deg"]))
    assert (1 + sp) / (1 - sp) == pytest.approx(N, rel=1e-9)
    assert 2 * f["cohesion"] * cp / (1 - sp) == pytest.approx(sc, rel=1e-9)
    assert res["bond_band_angle_deg"] == 60.0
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


def test_envelope_cli(tmp_path, capsys, printed_json):
    """brittle envelope --json: the last line has the fit and one row per run; bad input exits 2."""
    from brittle.cases import cli

    args = ["envelope", "--particles", "300", "--strain-rate", "0.4", "--out", str(tmp_path)]
    assert cli.main(args + ["--confinements", "0", "2e6", "--json"]) == 0
    res = printed_json()
    assert [r["confinement"] for r in res["rows"]] == [0.0, 2e6] and res["fit"]["points"] == 2
    assert (tmp_path / "envelope.md").exists()
    assert cli.main(args + ["--confinements", "1e6"]) == 2
    assert "at least two different confinements" in capsys.readouterr().err
    assert cli.main(args + ["--confinements", "0", "-1000000"]) == 2
    assert "confinement=-1000000.0" in capsys.readouterr().err
