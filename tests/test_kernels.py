"""Kernel bookkeeping: measured energies independent of how a run is cut into calls, the
drift check of the contact list, the NaN-propagating max speed."""
import math

import numpy as np
import pytest

from dem import kernels as kr
from dem.bonds import baseline_stiffness, install_bonds
from dem.material import Material
from dem.packing import random_packing
from dem.simulation import Simulation

MAT = Material(E=30e9, nu=0.22, tensile_strength=3e6, cohesion=3e6, friction_angle=30.0)


def pulled(n=300, size=0.01, seed=3):
    p = random_packing(n, size, size, radius=size / math.sqrt(n * math.pi), seed=seed)
    b = install_bonds(p.x, p.y, p.r, p.default_gap, MAT.thickness)
    baseline_stiffness(b, MAT)
    b.set_strength(MAT)
    sim = Simulation(p.x, p.y, p.r, b, MAT, local_damping=0.2)
    sim.fix(p.y < p.y.min() + 2 * p.r.mean())
    sim.fix(p.y > p.y.max() - 2 * p.r.mean(), dofs=("y",), velocity=2.0)
    return sim


def test_energies_do_not_depend_on_how_a_run_is_cut_into_calls():
    """Stored energies are summed on the last step of a call only; dissipation and work
    every step. One call of 3000 steps and 300 calls of 10 give the same run bit for bit."""
    whole, pieces = pulled(), pulled()
    whole.run(3000)
    for _ in range(300):
        pieces.run(10)
    assert whole.breaks().bond.size > 0 and whole.rebuilds > 1  # bonds broke, contacts searched again
    assert np.array_equal(whole.q, pieces.q)
    assert np.array_equal(whole.ledger, pieces.ledger)
    assert whole.energy()["residual_fraction"] == pieces.energy()["residual_fraction"]
    assert abs(whole.energy()["residual_fraction"]) < 1e-2


def test_stale_contact_list_only_when_a_disc_really_drifted():
    q_ref = np.zeros((3, 4))
    q = q_ref.copy()
    diag = np.zeros(kr.DIAG_SIZE)
    q[0, 2], q[1, 2] = 0.3, 0.4  # 0.5 from its position at the search
    assert kr.stale(q, q_ref, diag, 0.49)
    diag[kr.MAX_DRIFT] = 7.0  # a loose bound: reset to the true drift
    assert not kr.stale(q, q_ref, diag, 0.51)
    assert diag[kr.MAX_DRIFT] == pytest.approx(0.5, rel=1e-15)


def test_abs_max_is_the_max_magnitude_and_propagates_nan():
    x = np.array([[0.5, -3.25, 2.0], [1e-300, -0.0, 3.0]])
    assert kr.abs_max(x, 6) == 3.25
    assert kr.abs_max(x, 2) == 3.25 and kr.abs_max(x, 1) == 0.5
    x[1, 1] = np.nan
    assert np.isnan(kr.abs_max(x, 6))
    x[1, 1] = -np.inf
    assert kr.abs_max(x, 6) == np.inf
