"""Back-analysis of the fracture energy G_f (the paper's section 4, docs/theory.md, steps 1-9).

A scene factory builds the particle model for a trial G_f: factory(gf) -> (sim, loaded),
with the supports, damping and velocity ramp set and `loaded` the particles that the
displacement-controlled loading moves along +y at a constant velocity v (steps 1-4).
Each trial runs to the experiment's last displacement; its work W_c is the work of the
boundary forces on the particles (the ledger's boundary_work, step 6) over the
experiment's displacement range [d_0, d_n]. The experiment's work (step 8) is the
trapezoid of its force-displacement curve,

    W_e = sum_k (F_k + F_(k+1))/2 (d_(k+1) - d_k),        f(G_f) = W_c(G_f) - W_e,

and step 9 fits f against G_f by least squares with a polynomial p of degree 1 or 2
(R^2 = 1 - sum (f - p)^2 / sum (f - mean f)^2). The calibrated G_f is the root of p in
the bracket, the two neighbouring trials between which f changes sign (or at most half-way
from it to the next trials, where f ~ 0 at a bracketing trial).

Curves are per metre of thickness (t = 1 m: force N/m, work J/m).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brittle import checks
from brittle.checks import InputError
from brittle.sweep import sweep

MIN_POINTS = 5
MAX_DISPLACEMENT = 1.0  # m: a specimen displacement above it is a unit error (mm or um given as m)
MAX_FORCE = 1e8  # N/m: 100 MPa over a 1 m wide specimen; above it the force is not in N per m
# a curve to complete separation ends below SEPARATED of its peak force (warned of above
# it); one ending above UNSEPARATED has not softened at all (refused)
SEPARATED, UNSEPARATED = 0.1, 0.5
FIELD_SPLIT = re.compile(r"[,;\s]+")


@dataclass(frozen=True)
class Loading:
    """Displacement control: the loaded particles move along +y at `velocity` [m/s] up to
    `displacement` [m]; the curve is sampled about `samples` times."""

    velocity: float
    displacement: float
    samples: int = 500

    def __post_init__(self):
        checks.positive("velocity", self.velocity)
        checks.positive("displacement", self.displacement)
        checks.positive_int("samples", self.samples, minimum=2)


def force_dropped(force, fraction: float = 0.02, window: int = 10) -> bool:
    """Complete separation: after the peak, the force averaged over the last `window`
    samples is below `fraction` of the peak (averaged: an undamped specimen rings about
    the force it still carries)."""
    F = np.asarray(force, dtype=float)
    if F.size < window + 1 or int(np.argmax(F)) >= F.size - window:
        return False
    return bool(abs(F[-window:].mean()) < fraction * F.max())


def displacement_run(sim, loaded, loading: Loading, *, stop=None) -> dict:
    """Move `loaded` along +y at loading.velocity (x and theta as the scene set them) until
    their mean displacement reaches loading.displacement or stop(force) is true.

    Returns arrays per sample: displacement (mean y displacement of `loaded`), force (the
    sum over `loaded` of the y force the boundary applies, + in tension), step, and the
    ledger series (dem.simulation.LEDGER_KEYS, residual); 'energy': the final ledger;
    'stopped': whether stop ended the run."""
    idx = np.asarray(loaded)
    sim.fix(idx, dofs=("y",), velocity=loading.velocity)
    y0 = sim.q0[1, idx].mean()
    total = loading.displacement / (loading.velocity * sim.dt) + 0.5 * sim.ramp_steps
    every = max(1, int(total / loading.samples))
    rows, stopped = [], False
    while True:
        sim.run(every)
        e = sim.energy()
        rows.append({"displacement": sim.q[1, idx].mean() - y0, "force": sim.fb_prev[1, idx].sum(),
                     "step": sim.step_count, **e})
        if rows[-1]["displacement"] >= loading.displacement:
            break
        if stop is not None and stop([r["force"] for r in rows]):
            stopped = True
            break
    out = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    out["energy"] = sim.energy()
    out["stopped"] = stopped
    return out


@dataclass(frozen=True)
class Curve:
    """Force-displacement curve: displacement [m] strictly increasing, force [N/m]."""

    displacement: np.ndarray
    force: np.ndarray

    def work(self) -> float:
        """W_e: trapezoid of the force over the displacement."""
        d, F = self.displacement, self.force
        return float(np.sum(0.5 * (F[1:] + F[:-1]) * np.diff(d)))


def check_curve(d, F, source: str = "curve", lines=None) -> Curve:
    """Refuse a curve whose units cannot be right. Rules: at least MIN_POINTS points, all
    finite; displacement strictly increasing and |d| <= MAX_DISPLACEMENT (1 m);
    |F| <= MAX_FORCE (1e8 N/m); F > 0 somewhere (tension positive). `lines` gives
    each point's line number for the messages."""
    d = np.asarray(d, dtype=float)
    F = np.asarray(F, dtype=float)
    where = (lambda k: f"{source} line {lines[k]}") if lines is not None else (lambda k: f"{source} point {k}")
    if d.size < MIN_POINTS:
        raise InputError(f"{source}: {d.size} points; allowed: at least {MIN_POINTS} (displacement, force) rows")
    for name, a in (("displacement", d), ("force", F)):
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise InputError(f"{where(bad[0])}: {name}={float(a[bad[0]])!r}; allowed: finite numbers")
    back = np.flatnonzero(np.diff(d) <= 0)
    if back.size:
        k = back[0] + 1
        raise InputError(f"{where(k)}: displacement={float(d[k])!r} does not exceed the previous {float(d[k - 1])!r}; "
                         "allowed: strictly increasing displacement (one loading branch)")
    if d[0] < 0:
        raise InputError(f"{where(0)}: displacement={float(d[0])!r} m; allowed: >= 0, the opening from the "
                         "unloaded state (subtract the first displacement)")
    big = np.flatnonzero(np.abs(d) > MAX_DISPLACEMENT)
    if big.size:
        raise InputError(f"{where(big[0])}: displacement={float(d[big[0]])!r} m; allowed: "
                         f"|d| <= {MAX_DISPLACEMENT:g} m (displacements are in metres: convert mm or um)")
    big = np.flatnonzero(np.abs(F) > MAX_FORCE)
    if big.size:
        raise InputError(f"{where(big[0])}: force={float(F[big[0]])!r} N/m; allowed: |F| <= {MAX_FORCE:g} N per metre "
                         "of thickness (forces are in N/m: divide by the thickness, convert kN or MN)")
    if not np.any(F > 0):
        raise InputError(f"{source}: force <= 0 at every point (max {float(F.max())!r}); allowed: tension positive, "
                         "F > 0 somewhere")
    k, end = int(np.argmax(F)), float(F[-1]) / float(F.max())
    said = (f"{where(d.size - 1)}: the curve ends at force={float(F[-1])!r} N/m, {end:.0%} of its peak "
            f"{float(F.max())!r} N/m ({where(k)})")
    if end > UNSEPARATED:
        raise InputError(f"{said}: it never softens, not a complete separation; allowed: a curve to separation "
                         f"(its last force below {SEPARATED:.0%} of the peak)")
    if end > SEPARATED:
        checks.warn(f"{said}: not a complete separation; W_e and G_f miss the work of the rest of the tail")
    return Curve(d, F)


def read_curve(path) -> Curve:
    """Two columns, displacement [m] and force [N per m of thickness], separated by commas,
    semicolons or blanks; '#' starts a comment; a non-numeric first row is a header.
    Malformed rows and implausible units (check_curve) are refused with the line number."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"experiment={str(path)!r}: no such file; allowed: a CSV of displacement, force")
    d, F, lines = [], [], []
    header_seen = False
    for no, raw in enumerate(path.read_text(encoding="utf-8-sig").splitlines(), start=1):  # a BOM is no text
        text = raw.split("#", 1)[0].strip()
        if not text:
            continue
        fields = [x for x in FIELD_SPLIT.split(text) if x]
        try:
            values = [float(x) for x in fields]
        except ValueError:
            if not header_seen and not d:
                header_seen = True
                continue
            raise InputError(f"{path} line {no}: {raw.strip()!r} is not numeric; allowed: two numbers "
                             "(displacement m, force N/m)") from None
        if len(values) != 2:
            raise InputError(f"{path} line {no}: {len(values)} fields in {raw.strip()!r}; allowed: exactly 2 "
                             "(displacement m, force N/m)")
        header_seen = True
        d.append(values[0])
        F.append(values[1])
        lines.append(no)
    return check_curve(d, F, str(path), lines)


def work_between(run: dict, d0: float, d1: float) -> float:
    """Boundary work of a displacement_run between mean displacements d0 and d1 (linear
    interpolation of the ledger's boundary_work between samples; 0 before the first)."""
    d = np.concatenate([[0.0], run["displacement"]])
    w = np.concatenate([[0.0], run["boundary_work"]])
    if d1 > d[-1] * (1 + 1e-9):
        raise InputError(f"displacement={d1!r}: the run reached only {float(d[-1])!r} m")
    return float(np.interp(d1, d, w) - np.interp(d0, d, w))


def trial_work(factory, loading: Loading, d_range, gf: float) -> dict:
    """One trial (steps 3-6): factory(gf), loaded to loading.displacement; W_c over d_range."""
    sim, loaded = factory(gf)
    run = displacement_run(sim, loaded, loading)
    e = run["energy"]
    return {"gf": float(gf), "work": work_between(run, *d_range), "curve_work": Curve(
        run["displacement"], run["force"]).work(), "peak_force": float(run["force"].max()),
        "residual_fraction": e["residual_fraction"], "energy": e,
        "curve": {k: run[k] for k in ("displacement", "force", "boundary_work")}}


@dataclass(frozen=True)
class GfFit:
    """Root of the fitted f(G_f): gf, bracket (the trials around the sign change),
    coefficients of p (highest power first), degree and R^2."""

    gf: float
    bracket: tuple
    coefficients: tuple
    degree: int
    r2: float


def sign_change(gf, f) -> tuple:
    """The neighbouring trials (sorted by G_f) between which f changes sign; a trial with
    f = 0 brackets itself. InputError when there is none or more than one."""
    g = np.asarray(gf, dtype=float)
    f = np.asarray(f, dtype=float)
    o = np.argsort(g)
    g, f = g[o], f[o]
    zero = np.flatnonzero(f == 0)
    s = np.sign(f)
    k = np.flatnonzero(s[:-1] * s[1:] < 0)
    span = f"trials G_f = {g[0]:g} ... {g[-1]:g} J/m^2 (f = {f[0]:.4g} ... {f[-1]:.4g} J/m)"
    if k.size == 0 and zero.size == 0:
        side = "higher" if f.max() < 0 else "lower"
        raise InputError(f"trials: f = W_c - W_e does not change sign over {span}; allowed: trials that bracket "
                         f"the root: widen the trial range toward {side} G_f")
    if k.size + zero.size > 1:
        raise InputError(f"trials: f = W_c - W_e changes sign {k.size + zero.size} times over {span}, "
                         f"f = {np.array2string(f, precision=4)}; allowed: one sign change (f monotonic): "
                         "W_c(G_f) is noisier than the trial spacing, space the trials wider or use a larger scene")
    if zero.size:
        return (float(g[zero[0]]), float(g[zero[0]]))
    return (float(g[k[0]]), float(g[k[0] + 1]))


def check_trial_count(name: str, count: int, degree: int) -> None:
    """At least degree + 1 distinct trials for a degree-`degree` fit (`name`: how they were given)."""
    if count < degree + 1:
        raise InputError(f"{name}: {count} distinct G_f values; allowed: at least {degree + 1} for a degree-{degree} "
                         "fit")


def fit_root(gf, f, degree: int = 1) -> GfFit:
    """Least-squares polynomial f ~ p(G_f) of `degree` (1 or 2) and its root nearest the
    bracket, within half-way from the bracket to the neighbouring trials (a root just
    outside the bracket means f ~ 0 at a bracketing trial)."""
    degree = int(checks.choice("degree", degree, (1, 2)))
    g = np.asarray(gf, dtype=float)
    f = np.asarray(f, dtype=float)
    check_trial_count("trials", np.unique(g).size, degree)
    lo, hi = sign_change(g, f)
    c = np.polyfit(g, f, degree)
    ss_tot = float(np.sum((f - f.mean()) ** 2))
    r2 = 1.0 - float(np.sum((f - np.polyval(c, g)) ** 2)) / ss_tot if ss_tot > 0 else 1.0
    u = np.unique(g)
    i, j = np.searchsorted(u, lo), np.searchsorted(u, hi)
    left = 0.5 * (u[i - 1] + lo) if i > 0 else lo
    right = 0.5 * (hi + u[j + 1]) if j + 1 < u.size else hi
    roots = [float(x.real) for x in np.roots(c) if abs(x.imag) <= 1e-9 * abs(x.real) + 1e-300]
    inside = [x for x in roots if left <= x <= right]
    if not inside:
        raise InputError(f"fit: the degree-{degree} fit (R^2 = {r2:.4f}) has no root in [{left:g}, {right:g}] "
                         f"J/m^2 (the bracket [{lo:g}, {hi:g}] and half-way to the neighbouring trials); allowed: "
                         "a fit that crosses zero there: add trials inside the bracket or change the fit degree")
    root = min(inside, key=lambda x: abs(x - 0.5 * (lo + hi)))
    return GfFit(root, (lo, hi), tuple(float(x) for x in c), degree, r2)


def back_analysis(runner, trials, w_e: float, *, degree: int = 1, workers: int = 1, scheduler: str | None = None,
                  verify: bool = False, store=None) -> dict:
    """Steps 3-9: W_c = runner(gf) for every trial G_f (a float, or a dict with 'work'),
    f = W_c - W_e, the fit and its root (trials through brittle.sweep: `workers` processes
    or a dask `scheduler`; runner picklable unless workers == 1; finished trials kept in
    `store`, brittle.sweep). With verify, the root is run once more and
    'residual_work' = W_c(root) - W_e. Returns fit (GfFit), trials (one dict each, sorted
    by G_f, with gf, work, f) and residual_work (None without verify)."""
    gfs = sorted(checks.positive("trial G_f", g) for g in trials)
    w_e = float(w_e)
    if not math.isfinite(w_e):
        raise InputError(f"W_e={w_e!r}; allowed: a finite work in J/m")

    def row(g, r):
        out = dict(r) if isinstance(r, dict) else {"work": float(r)}
        out.update(gf=g, f=out["work"] - w_e)
        return out

    rows = [row(g, r) for g, r in zip(gfs, sweep(runner, gfs, workers, scheduler=scheduler, weights=gfs,
                                                                    desc="G_f trials", store=store))]
    fit = fit_root([r["gf"] for r in rows], [r["f"] for r in rows], degree)
    check = row(fit.gf, runner(fit.gf)) if verify else None
    return {"fit": fit, "trials": rows, "w_e": w_e, "verification": check,
            "residual_work": None if check is None else check["f"]}


def geometric_trials(centre: float, low: float = 0.5, high: float = 2.0, n: int = 5) -> list:
    """n trial values spaced geometrically from low*centre to high*centre."""
    checks.positive("centre", centre)
    n = checks.positive_int("n_trials", n, minimum=2)
    return [float(x) for x in centre * np.geomspace(low, high, n)]
