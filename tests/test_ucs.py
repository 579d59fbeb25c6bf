"""The uniaxial case end to end on a small pack (cases.ucs): P1 is after the peak and has a
crack that cuts the specimen; the summary carries what docs/results.md reports."""
import pytest

from cases.ucs import run_ucs


@pytest.mark.parametrize("top", ["free", "held"])
def test_small_ucs_reports_p1_after_the_peak(top):
    r = run_ucs(particles=400, strain_rate=0.4, progress=False, top=top)
    assert r["report_strain"] is not None and r["report_strain"] > r["strain_at_peak"]
    assert r["report_stress"] < r["peak_stress"]
    assert r["cut"] is True
    assert r["fracture_degree"] > r["fracture_degree_at_peak"] >= 0.0
    assert r["fracture_degree"] == pytest.approx(r["fracture_degree_tensile"] + r["fracture_degree_shear"])
    assert 0.0 <= r["band_angle_deg"] < 180.0 and 0.0 <= r["angle_to_mohr_coulomb_deg"] <= 60.0
    assert r["energy_residual"] < 0.01
    assert r["top"] == top and r["records"] == 600


def test_top_held_needs_the_particle_supports():
    from brittle.checks import InputError
    from cases.ucs import UCS_MATERIAL, build, ucs_pack

    with pytest.raises(InputError, match="top='held'.*platens='none'"):
        build(ucs_pack(200), UCS_MATERIAL, platens="steel", top="held")


def test_analyse_bisects_p1_to_the_break(tmp_path):
    from cases.ucs import analyse

    r = run_ucs(particles=400, strain_rate=0.4, progress=False, out=tmp_path, frames=1)
    a = analyse(tmp_path, seed=1, particles=400, widths=(2,))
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

    from cases.ucs import UCS_MATERIAL, Probe, build, hold_until_calm, ucs_pack, wave_transit_steps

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
