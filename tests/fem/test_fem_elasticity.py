"""P1 plane elasticity: patch test, per-region materials, Lame constants, refusals."""
import numpy as np
import pytest
import scipy.sparse.linalg as spla

from brittle.checks import InputError
from brittle.fem.elasticity import PlaneElasticity, edge_pressure_forces, factorize, lame
from brittle.fem.mesh import Layer, mesh_layers


def _boundary_nodes(triangles):
    edges = np.sort(triangles[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1)
    unique, count = np.unique(edges, axis=0, return_counts=True)
    return np.unique(unique[count == 1])


@pytest.mark.parametrize("plane", ["strain", "stress"])
def test_patch_linear_field_reproduced_on_distorted_mesh(plane):
    mesh = mesh_layers(0.1, [Layer("specimen", 0.0, 0.1)], 0.012)
    nodes = mesh.nodes.copy()
    boundary = _boundary_nodes(mesh.triangles)
    interior = np.setdiff1d(np.arange(len(nodes)), boundary)
    rng = np.random.default_rng(1)
    nodes[interior] += rng.uniform(-0.2, 0.2, (len(interior), 2)) * mesh.h  # distort
    body = PlaneElasticity(nodes, mesh.triangles, 30e9, 0.25, t=0.7, plane=plane)
    assert np.all(body.area > 0)
    grad = np.array([[2e-4, -1e-4], [3e-4, -5e-4]])  # u = grad @ x + c
    exact = nodes @ grad.T + [1e-5, -2e-5]
    fixed = np.concatenate([2 * boundary, 2 * boundary + 1])
    free = np.setdiff1d(np.arange(2 * len(nodes)), fixed)
    u = exact.ravel().copy()
    u[free] = 0.0
    u[free] = spla.spsolve(body.K[free][:, free].tocsc(), -(body.K @ u)[free])
    np.testing.assert_allclose(u, exact.ravel(), rtol=0, atol=1e-10 * np.abs(exact).max())
    lam, mu = lame(30e9, 0.25, plane)
    eps = 0.5 * (grad + grad.T)
    sigma = lam * np.trace(eps) * np.eye(2) + 2 * mu * eps
    stress = body.stress(u)
    scale = np.abs(sigma).max()
    for column, value in zip(stress.T, [sigma[0, 0], sigma[1, 1], sigma[0, 1]]):
        assert np.abs(column - value).max() < 1e-10 * scale
    energy = 0.5 * np.sum(sigma * eps) * 0.7 * body.area.sum()
    np.testing.assert_allclose(body.element_energy(u).sum(), energy, rtol=1e-10)
    np.testing.assert_allclose(0.5 * u @ (body.K @ u), energy, rtol=1e-10)


def test_lame_constants_closed_forms():
    E, nu = 70e9, 0.33
    lam, mu = lame(E, nu, "strain")
    assert lam == pytest.approx(E * nu / ((1 + nu) * (1 - 2 * nu)), rel=1e-14)
    assert mu == pytest.approx(E / (2 * (1 + nu)), rel=1e-14)
    lam_s, mu_s = lame(E, nu, "stress")
    assert lam_s == pytest.approx(2 * lam * mu / (lam + 2 * mu), rel=1e-14)  # lambda* of plane stress
    assert mu_s == mu
    lame(E, 0.5, "stress")  # incompressible is fine in plane stress


def test_two_materials_in_series_energy_is_sum_of_closed_forms():
    # Layers with equal lateral strain nu (1 + nu) p / E (plane strain) stay uniform when bonded.
    E1, nu1, E2 = 30e9, 0.3, 15e9
    nu2 = (-1 + np.sqrt(1 + 4 * nu1 * (1 + nu1) * E2 / E1)) / 2
    W, H1, H2, p, t = 0.1, 0.04, 0.06, 2e6, 1.5
    mesh = mesh_layers(W, [Layer("a", 0.0, H1), Layer("b", H1, H1 + H2)], 0.006)
    body = PlaneElasticity(mesh.nodes, mesh.triangles, np.where(mesh.region == 0, E1, E2),
                           np.where(mesh.region == 0, nu1, nu2), t=t)
    f = edge_pressure_forces(mesh.nodes, mesh.lines["b.top"], p, (0.0, -1.0), t)
    fixed = np.concatenate([2 * mesh.line_nodes("a.bottom") + 1, [2 * mesh.node_at(W / 2, 0.0)]])
    free = np.setdiff1d(np.arange(2 * len(mesh.nodes)), fixed)
    u = np.zeros(2 * len(mesh.nodes))
    u[free] = factorize(body.K[free][:, free])(f[free])
    energy = np.bincount(mesh.region, body.element_energy(u))
    closed = [p**2 * (1 - nu**2) * W * h * t / (2 * E) for E, nu, h in [(E1, nu1, H1), (E2, nu2, H2)]]
    np.testing.assert_allclose(energy, closed, rtol=1e-9)
    np.testing.assert_allclose(body.stress(u)[:, 1], -p, rtol=1e-9)


def test_pressure_forces_sum_and_direction():
    mesh = mesh_layers(0.1, [Layer("s", 0.0, 0.1)], 0.013)
    f = edge_pressure_forces(mesh.nodes, mesh.lines["s.top"], 3e6, (0.0, -1.0), 2.0)
    assert f[1::2].sum() == pytest.approx(-3e6 * 0.1 * 2.0, rel=1e-13)
    assert np.all(f[0::2] == 0)


@pytest.mark.parametrize(
    "E, nu, plane, match",
    [(-1e9, 0.3, "strain", "E=-1"), (30e9, 0.5, "strain", "nu=0.5"), (30e9, -1.0, "stress", "nu=-1"),
     (30e9, 0.6, "stress", "nu=0.6"), (30e9, 0.3, "membrane", "plane='membrane'")],
)
def test_bad_material_refused(E, nu, plane, match):
    with pytest.raises(InputError, match=match):
        lame(E, nu, plane)


def test_bad_thickness_refused():
    mesh = mesh_layers(0.1, [Layer("s", 0.0, 0.1)], 0.05)
    with pytest.raises(InputError, match="thickness=0"):
        PlaneElasticity(mesh.nodes, mesh.triangles, 30e9, 0.3, t=0)
