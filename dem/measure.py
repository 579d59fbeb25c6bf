"""Macro measurements on a particle assembly: affine strain fits and virial stress."""
from __future__ import annotations

import numpy as np


def affine_strain(x, y, ux, uy):
    """Least-squares affine fit u = u0 + (grad u) x over the given particles;
    returns the symmetric small strain [[exx, exy], [exy, eyy]]."""
    A = np.column_stack([np.ones_like(x), x, y])
    (_, gxx, gxy), *_ = np.linalg.lstsq(A, ux, rcond=None)
    (_, gyx, gyy), *_ = np.linalg.lstsq(A, uy, rcond=None)
    exy = 0.5 * (gxy + gyx)
    return np.array([[gxx, exy], [exy, gyy]])


def virial_stress(x, y, i, j, fn, fs, area):
    """Symmetric average stress sigma = (1/A) sum_b sym(f_b (x) l_b) of pair forces
    (fn > 0 in tension, fs along t = (-n_y, n_x)) with branch vectors l_b = x_j - x_i,
    over a region of `area` (per unit thickness: units Pa * t)."""
    lx, ly = x[j] - x[i], y[j] - y[i]
    d = np.hypot(lx, ly)
    nx, ny = lx / d, ly / d
    fx = fn * nx - fs * ny
    fy = fn * ny + fs * nx
    sxx = np.sum(fx * lx) / area
    syy = np.sum(fy * ly) / area
    sxy = 0.5 * np.sum(fx * ly + fy * lx) / area
    return np.array([[sxx, sxy], [sxy, syy]])


def isotropic_moduli(stress, strain):
    """E and nu of an isotropic 2D (plane-stress-form) material from one state:
    e_xx = (s_xx - nu s_yy)/E, e_yy = (s_yy - nu s_xx)/E, solved for (E, nu)."""
    sxx, syy = stress[0, 0], stress[1, 1]
    exx, eyy = strain[0, 0], strain[1, 1]
    # [exx, eyy] E = [sxx, syy] - nu [syy, sxx]  ->  unknowns (1/E, nu/E)
    M = np.array([[sxx, -syy], [syy, -sxx]])
    inv_e, nu_over_e = np.linalg.solve(M, [exx, eyy])
    return 1.0 / inv_e, nu_over_e / inv_e


def hex_interior_window(p, margin=0.25):
    """Interior rectangle (xl, xh, yl, yh) of a hex_lattice packing: whole lattice periods
    (a in x, two rows in y) with bounds between the grid of bond midpoints, so that it
    holds exactly 3 bonds per cell area sqrt(3)/2 a^2; `margin` of the columns and rows
    is left out on each side (the free edges' boundary layer)."""
    a, pitch = p.info["spacing"], p.info["row_pitch"]
    nc, nr = p.info["columns"], p.info["rows"]
    kx, ky = int(margin * nc), int(margin * nr)
    xl = p.x.min() + kx * a + a / 8
    yl = p.y.min() + ky * pitch + pitch / 4
    return xl, xl + (nc - 2 * kx - 1) * a, yl, yl + 2 * ((nr - 2 * ky) // 2 - 1) * pitch
