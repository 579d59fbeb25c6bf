"""Linear plane elasticity on P1 triangles with scikit-fem (one routine for every body).

Isotropic material per element, thickness t. Plane strain (eps_zz = 0):
    lambda = E nu / ((1 + nu)(1 - 2 nu)),  mu = E / (2 (1 + nu));
plane stress (sigma_zz = 0): lambda* = E nu / (1 - nu^2), same mu. In both,
    sigma = lambda tr(eps) I + 2 mu eps   (2x2 in-plane tensors),
    K = t * int grad_s(v) : sigma(grad_s(u)) dA,
    w = 1/2 sigma : eps = 1/2 (lambda tr(eps)^2 + 2 mu eps : eps),
so energies are per the thickness t (J/m for t = 1). DOFs are interleaved per
node: [ux0, uy0, ux1, uy1, ...]. P1 strains are constant per element, so a
one-point (centroid) rule integrates K exactly.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import Basis, BilinearForm, ElementTriP1, ElementVector, MeshTri, asm
from skfem.helpers import ddot, sym_grad, trace

from brittle.checks import InputError, choice, finite, in_range, positive

PLANES = ("strain", "stress")
_CENTROID = (np.array([[1.0 / 3.0], [1.0 / 3.0]]), np.array([0.5]))


def lame(E, nu, plane: str = "strain"):
    """In-plane Lame constants (lambda, mu) of (E, nu) for plane strain or stress.

    Refuses E <= 0 and nu outside (-1, 0.5) in plane strain, (-1, 0.5] in plane stress.
    """
    plane = choice("plane", plane, PLANES)
    E = np.asarray(E, dtype=float)
    nu = np.asarray(nu, dtype=float)
    for v in np.unique(E):
        positive("E", float(v))
    for v in np.unique(nu):
        in_range("nu", float(v), -1.0, 0.5, lo_open=True, hi_open=(plane == "strain"))
    mu = E / (2.0 * (1.0 + nu))
    lam = E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)) if plane == "strain" else E * nu / (1.0 - nu**2)
    return lam, mu


@BilinearForm
def _elasticity(u, v, w):
    eu, ev = sym_grad(u), sym_grad(v)
    return w.t * (w.lam * trace(eu) * trace(ev) + 2.0 * w.mu * ddot(eu, ev))


class PlaneElasticity:
    """A P1 body: nodes (n, 2), triangles (m, 3), per-element E and nu (scalars broadcast).

    `K` is the stiffness (csr, 2n x 2n); `element_energy(u)` the strain energy of each
    element, t * area * w; `strain(u)` / `stress(u)` the (m, 3) [xx, yy, xy] tensor
    components (engineering shear is 2 eps_xy; the xy entry here is the tensor one).
    """

    def __init__(self, nodes, triangles, E, nu, t: float = 1.0, plane: str = "strain"):
        self.t = positive("thickness", t)
        self.plane = plane
        self.nodes = np.asarray(nodes, dtype=float)
        self.triangles = np.asarray(triangles, dtype=np.int64)
        m = len(self.triangles)
        lam, mu = lame(np.broadcast_to(E, (m,)), np.broadcast_to(nu, (m,)), plane)
        self.lam, self.mu = lam, mu
        self.basis = Basis(MeshTri(np.ascontiguousarray(self.nodes.T),
                                   np.ascontiguousarray(self.triangles.T), validate=False),
                           ElementVector(ElementTriP1()), quadrature=_CENTROID)
        self.area = self.basis.dx[:, 0]
        self.K = asm(_elasticity, self.basis, lam=lam[:, None], mu=mu[:, None], t=self.t).tocsr()

    def strain(self, u) -> np.ndarray:
        """Element strains eps_xx, eps_yy, eps_xy from the interleaved displacement u."""
        g = self.basis.interpolate(np.asarray(u, dtype=float).ravel()).grad[..., 0]
        return np.column_stack([g[0, 0], g[1, 1], 0.5 * (g[0, 1] + g[1, 0])])

    def stress(self, u) -> np.ndarray:
        """Element stresses sigma_xx, sigma_yy, sigma_xy = lambda tr(eps) I + 2 mu eps."""
        e = self.strain(u)
        tr = e[:, 0] + e[:, 1]
        return np.column_stack([self.lam * tr + 2 * self.mu * e[:, 0],
                                self.lam * tr + 2 * self.mu * e[:, 1], 2 * self.mu * e[:, 2]])

    def energy_density(self, u) -> np.ndarray:
        """w = 1/2 (lambda tr(eps)^2 + 2 mu eps:eps) per element (J/m^3)."""
        e = self.strain(u)
        tr = e[:, 0] + e[:, 1]
        return 0.5 * (self.lam * tr**2 + 2 * self.mu * (e[:, 0] ** 2 + e[:, 1] ** 2 + 2 * e[:, 2] ** 2))

    def element_energy(self, u) -> np.ndarray:
        """Strain energy of each element, t * area * w (J per unit thickness for t = 1)."""
        return self.t * self.area * self.energy_density(u)


def edge_pressure_forces(nodes, edges, pressure: float, direction, t: float = 1.0) -> np.ndarray:
    """Consistent P1 nodal forces of a uniform pressure on `edges` ((k, 2) node pairs).

    Each edge of length L gets p L t / 2 on each end node along the unit vector
    `direction`; returns the interleaved (2n,) force vector (total p * sum(L) * t).
    """
    finite("pressure", pressure)
    d = np.asarray(direction, dtype=float)
    if d.shape != (2,) or not np.all(np.isfinite(d)) or abs(np.hypot(*d) - 1.0) > 1e-12:
        raise InputError(f"direction={tuple(np.ravel(direction))!r} must be a unit vector (dx, dy)")
    nodes = np.asarray(nodes, dtype=float)
    edges = np.asarray(edges, dtype=np.int64)
    length = np.linalg.norm(nodes[edges[:, 1]] - nodes[edges[:, 0]], axis=1)
    share = np.bincount(edges.ravel(), np.repeat(0.5 * pressure * t * length, 2), minlength=len(nodes))
    return (share[:, None] * np.asarray(direction, dtype=float)[None, :]).ravel()


def factorize(A):
    """Sparse direct factorisation of A; returns solve(b). UMFPACK when installed, else
    SuperLU with its COLAMD column ordering (2D reference, 130k DOFs: 3.3 s, against
    22 s with RCM and > 2 min with MMD on A^T + A)."""
    A = sp.csc_matrix(A)
    try:
        import scikits.umfpack  # noqa: F401  (optional, makes factorized use UMFPACK)
    except ImportError:
        return spla.splu(A, permc_spec="COLAMD").solve
    spla.use_solver(useUmfpack=True)
    return spla.factorized(A)
