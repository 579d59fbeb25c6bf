"""Static (implicit) solve of the bonded network: K u = f with supports, scipy.sparse.

Linearised about the stress-free reference, bond b contributes
K_b = kn B_n^T B_n + ks B_s^T B_s on the DOFs (u_i, v_i, th_i, u_j, v_j, th_j) with
B_n = [-n, 0, n, 0] and B_s = [-t, -l_i, t, -l_j]: the exact tangent of the explicit
model at zero load (docs/theory.md, 'Conventions'). DOF 3p + k is component k of particle p.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from brittle import checks


def pair_operators(x, y, i, j, ratio_i):
    """Rows B_n, B_s (m x 6) of every pair at positions (x, y), and the DOF map (m x 6)."""
    dx, dy = x[j] - x[i], y[j] - y[i]
    d = np.hypot(dx, dy)
    nx, ny = dx / d, dy / d
    li = d * ratio_i
    lj = d - li
    z = np.zeros_like(d)
    Bn = np.stack([-nx, -ny, z, nx, ny, z], axis=1)
    Bs = np.stack([ny, -nx, -li, -ny, nx, -lj], axis=1)
    dofs = np.stack([3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2], axis=1)
    return Bn, Bs, dofs


def spring_triplets(Bn, Bs, kn, ks, dofs):
    """COO triplets (rows, cols, values) of sum_b kn B_n^T B_n + ks B_s^T B_s for rows B_n,
    B_s (m x w) on the DOFs `dofs` (m x w): springs of any width w (pairs 6, a disc on a
    platen edge 7)."""
    w = dofs.shape[1]
    vals = kn[:, None, None] * Bn[:, :, None] * Bn[:, None, :] + ks[:, None, None] * Bs[:, :, None] * Bs[:, None, :]
    rows = np.repeat(dofs[:, :, None], w, axis=2)
    cols = np.repeat(dofs[:, None, :], w, axis=1)
    return rows.ravel(), cols.ravel(), vals.ravel()


def spring_stiffness(n_particles, x, y, i, j, ratio_i, kn, ks) -> sp.csr_matrix:
    """Assemble sum_b kn B_n^T B_n + ks B_s^T B_s (3N x 3N, symmetric)."""
    Bn, Bs, dofs = pair_operators(x, y, i, j, ratio_i)
    rows, cols, vals = spring_triplets(Bn, Bs, kn, ks, dofs)
    N = 3 * n_particles
    return sp.coo_matrix((vals, (rows, cols)), shape=(N, N)).tocsr()


def pair_energies(u, x, y, i, j, ratio_i, kn, ks):
    """Per-pair strain energy 1/2 (kn dn^2 + ks ds^2) of the linear displacement u (3N,)."""
    Bn, Bs, dofs = pair_operators(x, y, i, j, ratio_i)
    ue = u[dofs]
    dn = np.einsum("mk,mk->m", Bn, ue)
    ds = np.einsum("mk,mk->m", Bs, ue)
    return 0.5 * (kn * dn ** 2 + ks * ds ** 2), dn, ds


class MechanismError(RuntimeError):
    """The load drives a zero-stiffness mode (a floating particle or cluster)."""


def solve_supported(K: sp.spmatrix, f: np.ndarray, fixed: np.ndarray, *, rtol: float = 1e-6):
    """Solve K u = f with u = 0 on the DOFs flagged in `fixed`.

    DOFs without stiffness (e.g. rotations when ks = 0, unbonded particles) carry no
    energy and are held at zero. The rest is factorised once with a regularisation
    1e-12 mean(diag K) and the solution refined against the plain K (mechanisms such as
    dangling discs stay at rest); a load that drives a mechanism leaves a residual and
    is refused.
    Returns u (with zeros on fixed DOFs) and the reactions r = K u - f on fixed DOFs.
    """
    K = sp.csr_matrix(K)
    f = np.asarray(f, dtype=float)
    diag = K.diagonal()
    scale = diag.max() if diag.size and diag.max() > 0 else 1.0
    held = fixed | (diag <= 1e-14 * scale)
    free = np.flatnonzero(~held)
    if free.size == 0:
        raise checks.InputError("static solve: every DOF is fixed or has no stiffness")
    Kff = K[free][:, free].tocsc()
    ff = f[free]
    fnorm = np.linalg.norm(ff)
    stray = np.flatnonzero(held & ~fixed & (np.abs(f) > rtol * max(fnorm, np.abs(f).max())))
    if stray.size:  # a load where nothing resists it: no static answer
        raise MechanismError(f"static solve: particle {stray[0] // 3} carries a load on a DOF without stiffness "
                             f"({['x', 'y', 'theta'][stray[0] % 3]}, {f[stray[0]]:.3g}); bond or support it")
    # one factorisation of K + eps I and iterative refinement against the plain K: exact
    # for a regular K, and dangling discs or rattlers (mechanisms no load drives) do not
    # need a second try
    eps = 1e-12 * Kff.diagonal().mean()
    lu = spla.splu((Kff + eps * sp.identity(free.size, format="csc")).tocsc(), permc_spec="COLAMD")
    uf = lu.solve(ff)
    for _ in range(3):
        uf = uf - lu.solve(Kff @ uf - ff)
    res = Kff @ uf - ff if np.all(np.isfinite(uf)) else None
    rel = np.inf if res is None else np.linalg.norm(res) / (fnorm if fnorm > 0 else 1.0)
    if rel > rtol:
        worst = free[np.argmax(np.abs(res))] if res is not None else free[0]
        raise MechanismError(
            f"static solve: the load drives a mechanism (residual {rel:.2e} relative, worst at particle "
            f"{worst // 3}); support or bond the floating particles")
    u = np.zeros_like(f)
    u[free] = uf
    reactions = K @ u - f
    reactions[~fixed] = 0.0
    return u, reactions


def gershgorin_timestep(K: sp.spmatrix, mass: np.ndarray, idle=None) -> tuple[float, int]:
    """Critical step 2/omega_max, with omega_max^2 bounded by Gershgorin on the symmetric
    M^-1/2 K M^-1/2: omega^2 <= max_k sum_l |K_kl| / sqrt(m_k m_l) (a safe per-DOF bound,
    rotations included, consistent in units). `idle` (per DOF, omega^2) bounds DOFs that
    no spring holds yet but a contact may (free particles). Returns (dt_crit, limiting DOF)."""
    s = 1.0 / np.sqrt(mass)
    A = sp.diags(s) @ abs(K) @ sp.diags(s)
    ratio = np.asarray(A.sum(axis=1)).ravel()
    if idle is not None:
        ratio = np.where(ratio > 0, ratio, idle)
    k = int(np.argmax(ratio))
    if ratio[k] <= 0:
        return np.inf, k
    return 2.0 / np.sqrt(ratio[k]), k
