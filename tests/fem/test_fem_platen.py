"""A platen meshed alone (for the coupling layer): matrices, faces, loads, time step."""
import numpy as np
import pytest
import scipy.linalg

from brittle.checks import InputError
from brittle.fem.elasticity import factorize, lame
from brittle.fem.platen import STEEL_E, STEEL_NU, STEEL_RHO, build_platen

W, TP, P = 0.1, 0.02, 1e6


@pytest.mark.parametrize("side, lo, hi", [("bottom", -TP, 0.0), ("top", 0.1, 0.1 + TP)])
def test_faces_mass_and_fixed_dofs(side, lo, hi):
    y0 = 0.0 if side == "bottom" else 0.1
    pl = build_platen(W, TP, y0=y0, side=side, t=2.0, n_along=20)
    assert pl.nodes[:, 1].min() == pytest.approx(lo) and pl.nodes[:, 1].max() == pytest.approx(hi)
    assert abs(pl.K - pl.K.T).max() < 1e-6 * abs(pl.K).max()
    np.testing.assert_allclose(pl.mass[0::2].sum(), STEEL_RHO * W * TP * 2.0, rtol=1e-12)
    np.testing.assert_array_equal(pl.mass[0::2], pl.mass[1::2])
    e = pl.contact_edges  # a left-to-right chain along y = y0 covering [0, W]
    np.testing.assert_allclose(pl.nodes[e, 1], y0, atol=1e-15)
    np.testing.assert_array_equal(e[1:, 0], e[:-1, 1])
    assert pl.nodes[e[0, 0], 0] == 0.0 and pl.nodes[e[-1, 1], 0] == pytest.approx(W)
    assert np.all(np.diff(pl.nodes[pl.contact_nodes, 0]) > 0)
    assert 18 <= len(e) <= 22  # about n_along edges
    outer = hi if side == "top" else lo
    np.testing.assert_allclose(pl.nodes[pl.load_face_nodes, 1], outer, atol=1e-15)
    f = pl.pressure_forces(P)
    assert f[1::2].sum() == pytest.approx((-1 if side == "top" else 1) * P * W * 2.0, rel=1e-13)
    if side == "bottom":  # both DOFs of every node on the outer face y = -TP, found by position
        outer_nodes = np.flatnonzero(np.abs(pl.nodes[:, 1] - lo) < 1e-12)
        assert outer_nodes.size >= 21
        np.testing.assert_array_equal(pl.fixed_dofs, np.sort(np.r_[2 * outer_nodes, 2 * outer_nodes + 1]))
    else:
        assert pl.fixed_dofs.size == 0


def test_top_platen_energy_closed_form():
    pl = build_platen(W, TP, y0=0.1, side="top", h=0.004)
    contact = pl.contact_nodes
    fixed = np.concatenate([2 * contact + 1, [2 * contact[np.argmin(np.abs(pl.nodes[contact, 0] - W / 2))]]])
    free = np.setdiff1d(np.arange(len(pl.mass)), fixed)
    u = np.zeros(len(pl.mass))
    u[free] = factorize(pl.K[free][:, free])(pl.pressure_forces(P)[free])
    closed = P**2 * (1 - STEEL_NU**2) * W * TP / (2 * STEEL_E)
    assert pl.strain_energy(u) == pytest.approx(closed, rel=1e-10)


def test_bottom_platen_reaction_balances_load():
    pl = build_platen(W, TP, side="bottom", n_along=25)
    f = np.zeros(len(pl.mass))  # pressure P pushing down on the contact face
    length = np.diff(pl.nodes[pl.contact_nodes, 0])
    np.add.at(f, 2 * pl.contact_edges + 1, -0.5 * P * length[:, None])
    free = np.setdiff1d(np.arange(len(pl.mass)), pl.fixed_dofs)
    u = np.zeros(len(pl.mass))
    u[free] = factorize(pl.K[free][:, free])(f[free])
    reaction = pl.K @ u - f
    assert reaction[2 * pl.load_face_nodes + 1].sum() == pytest.approx(P * W, rel=1e-10)
    # between uniaxial strain (eps_xx = 0 everywhere) and free lateral faces
    lam, mu = lame(STEEL_E, STEEL_NU)
    assert (P**2 * W * TP / (2 * (lam + 2 * mu)) < pl.strain_energy(u)
            < P**2 * (1 - STEEL_NU**2) * W * TP / (2 * STEEL_E))


def test_critical_time_step_eigsh_matches_dense_and_gershgorin_is_safe():
    pl = build_platen(W, TP, side="bottom", n_along=10)
    free = np.setdiff1d(np.arange(len(pl.mass)), pl.fixed_dofs)
    K = pl.K[free][:, free].toarray()
    omega2 = scipy.linalg.eigh(K, np.diag(pl.mass[free]), eigvals_only=True).max()
    dt = pl.critical_time_step()
    assert dt == pytest.approx(2 / np.sqrt(omega2), rel=1e-8)
    assert pl.critical_time_step("gershgorin") <= dt
    lam, mu = lame(STEEL_E, STEEL_NU)
    c_p = np.sqrt((lam + 2 * mu) / STEEL_RHO)  # P-wave speed: dt ~ h / c_p in order of magnitude
    assert 0.05 < dt / (W / 10 / c_p) < 1.0
    finer = build_platen(W, TP, side="bottom", n_along=20).critical_time_step()
    assert 0.35 < finer / dt < 0.65  # dt scales with h


def test_bad_platen_input_refused():
    with pytest.raises(InputError, match="side='left'"):
        build_platen(W, TP, side="left", n_along=10)
    with pytest.raises(InputError, match="give exactly one"):
        build_platen(W, TP, n_along=10, h=0.01)
    with pytest.raises(InputError, match="give exactly one"):
        build_platen(W, TP)
    with pytest.raises(InputError, match="thickness=0"):
        build_platen(W, 0.0, n_along=10)
    with pytest.raises(InputError, match="n_along=1"):
        build_platen(W, TP, n_along=1)
    with pytest.raises(InputError, match="method='lanczos'"):
        build_platen(W, TP, n_along=4).critical_time_step("lanczos")
