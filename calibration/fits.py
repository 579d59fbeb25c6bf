"""Calibration laws fitted to (N-bar, U_dem) and their alpha(N-bar) = U_dem / U_fem.

- paper (Eq. 8): y = a N^b, least squares on log y = log a + b log N; alpha = (a/U_fem) N^b,
  alpha = 1 at N = (U_fem/a)^(1/b);
- rival (docs/theory.md, 'Closed forms': moduli scale with N - N_c): alpha = A / (N - N_c), i.e.
  y = U_fem A / (N - N_c), nonlinear least squares on y (started from the straight line
  1/y = (N - N_c) / (U_fem A)); alpha = 1 at N = N_c + A;
- extended (calibration.descriptors, two variables: the affine energy U_aff and the
  non-affinity r): alpha = [U_aff / (1 - lam r - mu r^2) + U_i] / U_fem, the bonds'
  affine energy raised by the non-affine relaxation (1/(1 - r) if r were exact and the
  relaxation isotropic; lam absorbs the truncation of r after k sweeps, mu the rest)
  plus the interface springs in series; lam, mu by least squares on the relative
  residual.
R^2 = 1 - sum (y - y_fit)^2 / sum (y - mean y)^2 on y itself for every law (r2), and on
log y for the power law (r2_log, what its least squares maximises).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from brittle import checks


def r_squared(y, y_fit) -> float:
    y, y_fit = np.asarray(y, float), np.asarray(y_fit, float)
    ss = np.sum((y - y.mean()) ** 2)
    return float(1.0 - np.sum((y - y_fit) ** 2) / ss) if ss > 0 else float("nan")


def _points(x, y, minimum=2):
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.shape != y.shape or x.ndim != 1:
        raise checks.InputError(f"x and y must be 1-D of one length, got shapes {x.shape}, {y.shape}")
    if x.size < minimum:
        raise checks.InputError(f"a fit needs at least {minimum} points, got {x.size}")
    if np.any(~np.isfinite(x) | ~np.isfinite(y)) or np.any(x <= 0) or np.any(y <= 0):
        raise checks.InputError("fit points must be finite and > 0")
    return x, y


def power_law(x, y) -> dict:
    """y = a x^b by least squares in log-log (paper's fit)."""
    x, y = _points(x, y)
    b, log_a = np.polyfit(np.log(x), np.log(y), 1)
    a = float(np.exp(log_a))
    fit = a * x**b
    return {"a": a, "b": float(b), "r2": r_squared(y, fit), "r2_log": r_squared(np.log(y), np.log(fit))}


def power_alpha(fit: dict, u_fem: float) -> dict:
    """alpha(N) = (a/U_fem) N^b and the N where alpha = 1."""
    a = fit["a"] / u_fem
    return {"alpha_a": a, "alpha_b": fit["b"], "coordination_at_alpha_1": float(a ** (-1.0 / fit["b"]))}


def rival(x, y, u_fem: float) -> dict:
    """alpha = A / (N - N_c) fitted on y = U_fem alpha (module docstring)."""
    x, y = _points(x, y, minimum=3)
    slope, icpt = np.polyfit(x, 1.0 / y, 1)
    A0 = 1.0 / (u_fem * slope) if slope > 0 else 1.0
    nc_max = x.min() - 1e-6
    nc0 = min(-icpt / slope if slope > 0 else 0.0, nc_max - 1e-3)
    sol = least_squares(lambda p: u_fem * p[0] / (x - p[1]) - y, [max(A0, 1e-6), nc0],
                        bounds=([0.0, -np.inf], [np.inf, nc_max]))
    A, nc = map(float, sol.x)
    return {"A": A, "N_c": nc, "r2": r_squared(y, u_fem * A / (x - nc)), "coordination_at_alpha_1": nc + A}


def rival_alpha(fit: dict, x):
    return fit["A"] / (np.asarray(x, float) - fit["N_c"])


def extended_alpha(params, u_affine, nonaffinity, u_interface, u_fem):
    """alpha = [U_aff / (1 - lam r - mu r^2) + U_i] / U_fem."""
    lam, mu = params
    r = np.asarray(nonaffinity, float)
    return (np.asarray(u_affine) / (1.0 - lam * r - mu * r**2) + np.asarray(u_interface)) / u_fem


def extended(u_affine, nonaffinity, u_interface, alpha, u_fem) -> dict:
    """Fit lam, mu of extended_alpha to measured alpha (relative residuals)."""
    u_affine, a = _points(u_affine, alpha, minimum=3)
    r = np.asarray(nonaffinity, float)
    if r.shape != a.shape or not np.all(np.isfinite(r) & (r >= 0) & (r < 1)):
        raise checks.InputError("nonaffinity must hold one finite value in [0, 1) per point")
    sol = least_squares(lambda p: extended_alpha(p, u_affine, r, u_interface, u_fem) / a - 1.0, [1.0, 0.0])
    lam, mu = map(float, sol.x)
    fit = extended_alpha((lam, mu), u_affine, r, u_interface, u_fem)
    return {"lambda": lam, "mu": mu, "r2": r_squared(a * u_fem, fit * u_fem)}
