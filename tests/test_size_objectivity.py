"""Notched direct tension (cases.size_objectivity): the notch cut, the brittle bond's
stored energy per broken area growing with r, the softening bond's G_f per separated bond."""
import numpy as np
import pytest

from cases.size_objectivity import MATERIAL, Specimen, measure, notch_bonds, notched_tension
from dem.bonds import Bonds


def test_notch_cuts_only_bonds_crossing_the_line_left_of_its_tip():
    x = np.array([0.1, 0.1, 0.5, 0.5, 0.3, 0.3])
    y = np.array([0.4, 0.6, 0.4, 0.6, 0.2, 0.3])
    b = Bonds(i=np.array([0, 2, 4, 0]), j=np.array([1, 3, 5, 3]), L0=np.ones(4), ratio_i=np.full(4, 0.5),
              area=np.ones(4), length=np.ones(4))
    # (0,1) crosses y = 0.5 at x = 0.1, (2,3) at 0.5, (4,5) does not cross, (0,3) at 0.3
    assert notch_bonds(x, y, b, height=1.0, length=0.35).tolist() == [True, False, False, True]


def test_copies_are_independent_and_thin():
    one, top1 = notched_tension(1e-3, "brittle")
    two, top2 = notched_tension(1e-3, "brittle", specimen=Specimen(copies=2))
    assert two.n == 2 * one.n and top2.size > top1.size
    assert two.material.thickness == pytest.approx(0.5 * one.material.thickness)
    assert np.allclose(two.q[0, :one.n], one.q[0]) and two.bonds.n == pytest.approx(2 * one.bonds.n, rel=0.1)
    assert np.all((two.bonds.i < one.n) == (two.bonds.j < one.n))  # no bond joins the copies


def test_brittle_release_grows_with_radius_softening_dissipates_gf():
    coarse, fine = (measure(r, "brittle") for r in (1e-3, 0.5e-3))
    ratio = coarse["dfrac_per_area"] / fine["dfrac_per_area"]
    assert 1.5 < ratio < 2.5  # U/A = sigma_t^2 r / E
    assert coarse["dfrac_per_area"] == pytest.approx(MATERIAL.tensile_strength**2 * 1e-3 / MATERIAL.E, rel=0.5)
    soft = measure(1e-3, "softening")
    assert soft["separated"] and soft["separated_bonds_per_area"] == pytest.approx(MATERIAL.fracture_energy,
                                                                                  rel=1e-9)
    assert abs(soft["residual_fraction"]) < 0.01
