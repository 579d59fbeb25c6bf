"""Notched direct tension (brittle.lab.specimens, brittle.lab.size_objectivity): the notch cut, the separation test,
the brittle bond's stored energy per broken area growing with r, the softening bond's G_f
per separated bond, and the correction paying its bank where the specimen stores enough."""
import numpy as np
import pytest

from brittle.dem.bonds import Bonds
from brittle.lab.size_objectivity import disconnected, measure, separation
from brittle.lab.specimens import MATERIAL, Specimen, notch_bonds, notched_tension


def test_notch_cuts_only_bonds_crossing_the_line_left_of_its_tip():
    x = np.array([0.1, 0.1, 0.5, 0.5, 0.3, 0.3])
    y = np.array([0.4, 0.6, 0.4, 0.6, 0.2, 0.3])
    b = Bonds(i=np.array([0, 2, 4, 0]), j=np.array([1, 3, 5, 3]), L0=np.ones(4), ratio_i=np.full(4, 0.5),
              area=np.ones(4), length=np.ones(4))
    # (0,1) crosses y = 0.5 at x = 0.1, (2,3) at 0.5, (4,5) does not cross, (0,3) at 0.3
    assert notch_bonds(x, y, b, height=1.0, length=0.35).tolist() == [True, False, False, True]


def test_double_notch_is_symmetric_and_leaves_the_ligament():
    sp = Specimen()
    sim, _ = notched_tension(0.08, "brittle", specimen=sp)
    cut = sim.bonds.state != 0
    xm = 0.5 * (sim.q[0, sim.bonds.i] + sim.q[0, sim.bonds.j])
    assert cut.sum() >= 4
    assert np.all((xm[cut] < 0.25 * sp.width) | (xm[cut] > 0.75 * sp.width))
    assert np.any(xm[cut] < 0.5 * sp.width) and np.any(xm[cut] > 0.5 * sp.width)
    assert sp.ligament == pytest.approx(0.6 * sp.width)
    assert Specimen(double=False).ligament == pytest.approx(0.8 * sp.width)


def test_disconnected_sees_the_last_intact_path():
    sim, top = notched_tension(0.08, "brittle")
    bottom = np.setdiff1d(np.flatnonzero(sim.fixed[1]), top)
    assert not disconnected(sim, bottom, top)
    y = sim.q[1]
    mid = sim.bonds.state == 0
    cross = mid & ((y[sim.bonds.i] - 0.5) * (y[sim.bonds.j] - 0.5) < 0)
    sim.bonds.state[cross] = 1
    assert disconnected(sim, bottom, top)
    stop = separation(sim, top, window=3)
    assert not stop([1.0] * 9) and not stop([1.0] * 10)  # apart at sample 10, window not yet over
    assert stop([1.0] * 13)


def test_separation_averages_the_ringing_and_waits_for_the_bank():
    """Undamped, the halves ring about the force still carried: the mean decides. The
    correction's bank must be paid (to BANK_TOLERANCE of D_frac) before the run ends."""
    from brittle.dem.layout import BANK, D_FRAC

    sim, top = notched_tension(0.08, "correction")
    ringing = [1.0] + [0.005 + 0.15 * np.sin(2 * np.pi * k / 7) for k in range(140)]  # 20 periods
    assert not separation(sim, top, window=70)(ringing[:60])  # the window reaches the peak
    sim.ledger[D_FRAC], sim.ledger[BANK] = 100.0, -1.0
    assert not separation(sim, top, window=70)(ringing)
    sim.ledger[BANK] = -0.05
    assert separation(sim, top, window=70)(ringing)
    assert not separation(sim, top, window=70)([1.0] + [0.03 + x for x in ringing[1:]])  # 3.5 % carried


def test_copies_are_independent_and_thin():
    one, top1 = notched_tension(0.08, "brittle")
    two, top2 = notched_tension(0.08, "brittle", specimen=Specimen(copies=2))
    assert two.n == 2 * one.n and top2.size > top1.size
    assert two.material.thickness == pytest.approx(0.5 * one.material.thickness)
    assert np.allclose(two.q[0, :one.n], one.q[0]) and two.bonds.n == pytest.approx(2 * one.bonds.n, rel=0.1)
    assert np.all((two.bonds.i < one.n) == (two.bonds.j < one.n))  # no bond joins the copies


def test_brittle_release_grows_with_radius_softening_dissipates_gf():
    coarse, fine = (measure(r, "brittle") for r in (0.08, 0.04))
    ratio = coarse["dfrac_per_area"] / fine["dfrac_per_area"]
    assert 1.5 < ratio < 3.0  # U/A = sigma_t^2 r / E
    assert coarse["dfrac_per_area"] == pytest.approx(MATERIAL.tensile_strength**2 * 0.08 / MATERIAL.E, rel=0.5)
    soft = measure(0.08, "softening")
    assert soft["separated"] and soft["separated_bonds_per_area"] == pytest.approx(MATERIAL.fracture_energy,
                                                                                  rel=1e-9)
    # separations return their release: D_frac is the softening's (separated + diffuse) and shear breaks'
    assert soft["fracture_dissipation"] == pytest.approx(soft["separated_dissipation"] + soft["diffuse_dissipation"]
                                                         + soft["shear_dissipation"], rel=1e-9)
    assert abs(soft["residual_fraction"]) < 1e-3 and abs(coarse["residual_fraction"]) < 1e-3


def test_correction_pays_its_bank_when_the_specimen_stores_enough():
    """Default specimen (ligament 9 l_ch, H = 6 l_ch), coarsest radius: the elastic energy at
    the peak is about G_f A_b, the released kinetic energy pays the bank (docs/results.md)."""
    row = measure(0.08, "correction")
    assert row["separated"] and row["bank"] == pytest.approx(0.0, abs=1e-3 * row["fracture_dissipation"])
    assert row["stored_over_owed"] > 0.5
    assert row["dfrac_per_area"] == pytest.approx(MATERIAL.fracture_energy, rel=1e-6)
    assert row["paid_per_area"] == pytest.approx(MATERIAL.fracture_energy, rel=0.02)
    assert abs(row["residual_fraction"]) < 0.02


def test_default_scenes_are_in_the_localised_regime():
    """l_ch = E G_f / sigma_t^2 above the coarsest radius (bonds can soften) and well below
    the ligament (the crack localises), for the size study and for `brittle gf`'s trials."""
    from brittle.lab.fracture_energy import SCENE
    from brittle.lab.size_objectivity import RADII

    def lch(gf):
        return MATERIAL.E * gf / MATERIAL.tensile_strength**2

    sp = Specimen()
    assert max(RADII) < lch(MATERIAL.fracture_energy) < sp.ligament / 5
    g = Specimen(width=SCENE["width"], height=SCENE["height"], notch=SCENE["notch"])
    for gf in (30.0, 60.0):  # the default trials' lower half
        assert SCENE["radius"] < lch(gf) < g.ligament / 5
