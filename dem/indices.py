"""Fracture indices (the paper's section 5 and the project's reading of it: docs/theory.md, 'Fracture indices').

Pure functions on plain arrays, so each is testable on synthetic crack fields:
break positions (x, y), areas A_k and modes (1 tensile, 2 shear) from a BreakRecord,
the particles (i, j) of each broken bond, particle positions (px, py) and radii r,
and the specimen box (x_min, y_min, x_max, y_max) or (L_x, L_y) for a box at the origin.

Conventions.
- Fracture degree D = A_b / A_t (Eq. 12), A_t = Σ A_c over all bonds of the elastic state.
- The literal Eq. 13–16 (cumulative field, its gradient, the volume integral and its
  normalisation) are provided and labelled "literal": the integral reduces to
  A_b·(L_y − ȳ), A_b·(L_x − x̄), a measure of position, not of penetration or direction.
- Penetration (the default DD_i): extent along axis i of the largest crack cluster over L_i.
  A cluster is a set of broken bonds connected through shared particles; its extent is
  that of its particles' discs (centre ± radius), so a crack that runs from face to face
  gives 1 (slightly more if the specimen has bulged beyond the box).
- Direction (the default): principal axis of the area-weighted covariance of break
  positions, as a unit vector with u_y >= 0 and an angle to x in [0°, 180°).
- Fabric: F = Σ A_k n_k⊗n_k / Σ A_k with n_k the unit bond normal (from particle i to j).
  The bond normal is the normal of the micro-crack face, so F's principal direction is the
  mean micro-crack *normal*: a crack trace at θ (bonds crossing the trace broken) has
  fabric angle θ ± 90°; axial splitting under vertical load has fabric angle ≈ 0°.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from brittle import checks
from brittle.dem.bonds import BROKEN_SHEAR, BROKEN_TENSILE, INTACT

InputError = checks.InputError


# ----- validation ---------------------------------------------------------------------
def _array(name, value, n=None, ref="x", dtype=float) -> np.ndarray:
    a = np.asarray(value, dtype=float).ravel()
    if not np.all(np.isfinite(a)):
        k = int(np.flatnonzero(~np.isfinite(a))[0])
        raise InputError(f"{name}[{k}]={float(a[k])!r} must be a finite number")
    if dtype is not float:
        bad = a != np.round(a)
        if np.any(bad):
            k = int(np.flatnonzero(bad)[0])
            raise InputError(f"{name}[{k}]={float(a[k])!r} must be an integer")
        a = a.astype(dtype)
    if n is not None and len(a) != n:
        raise InputError(f"{name} has length {len(a)}, allowed: the length of {ref} ({n})")
    return a


def _areas(name, value, n=None, ref="x") -> np.ndarray:
    a = _array(name, value, n, ref)
    if np.any(a < 0):
        k = int(np.argmin(a))
        raise InputError(f"{name}[{k}]={float(a[k])!r} must be >= 0")
    return a


def _indices(name, value, n, n_particles, ref="x") -> np.ndarray:
    a = _array(name, value, n, ref, dtype=np.int64)
    bad = (a < 0) | (a >= n_particles)
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise InputError(f"{name}[{k}]={a[k]} is outside the allowed range [0, {n_particles - 1}]")
    return a


def box_of(box) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) from a 4-tuple or from (L_x, L_y) (box at the origin)."""
    b = [float(v) for v in _array("box", box)]
    if len(b) == 2:
        b = [0.0, 0.0, b[0], b[1]]
    if len(b) != 4:
        raise InputError(f"box={box!r} has {len(b)} entries, allowed: 2 (L_x, L_y) or 4 (x_min, y_min, x_max, y_max)")
    checks.positive("box width x_max - x_min", b[2] - b[0])
    checks.positive("box height y_max - y_min", b[3] - b[1])
    return tuple(b)


def _inside(x, y, box):
    x0, y0, x1, y1 = box
    out = (x < x0) | (x > x1) | (y < y0) | (y > y1)
    if np.any(out):
        k = int(np.flatnonzero(out)[0])
        raise InputError(f"break {k} at ({float(x[k])!r}, {float(y[k])!r}) lies outside the box {box}, "
                         "allowed: inside [x_min, x_max] x [y_min, y_max]")


# ----- fracture degree ------------------------------------------------------------------
class Degree(NamedTuple):
    total: float
    tensile: float
    shear: float


def fracture_degree(area, state) -> Degree:
    """D = A_b / A_t (Eq. 12) from all bonds of the elastic state.

    A_t = Σ A_c over every bond; A_b = Σ A_c over broken ones; D_t and D_s count only
    tensile resp. shear breaks (D = D_t + D_s).
    """
    a = _areas("area", area)
    s = _array("state", state, len(a), "area", dtype=np.int64)
    bad = ~np.isin(s, (INTACT, BROKEN_TENSILE, BROKEN_SHEAR))
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise InputError(f"state[{k}]={s[k]} is not one of 0 (intact), 1 (tensile), 2 (shear)")
    at = checks.positive("total bond area A_t", a.sum())
    t, sh = a[s == BROKEN_TENSILE].sum() / at, a[s == BROKEN_SHEAR].sum() / at
    return Degree(t + sh, t, sh)


class DegreeSeries(NamedTuple):
    step: np.ndarray
    total: np.ndarray
    tensile: np.ndarray
    shear: np.ndarray


def _modes(mode, n, ref="x"):
    m = _array("mode", mode, n, ref, dtype=np.int64)
    bad = ~np.isin(m, (BROKEN_TENSILE, BROKEN_SHEAR))
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise InputError(f"mode[{k}]={m[k]} is not one of 1 (tensile), 2 (shear)")
    return m


def fracture_degree_series(total_area, step, area, mode, steps=None) -> DegreeSeries:
    """Cumulative D(s) = Σ_{step_k <= s} A_k / A_t, split into tensile and shear.

    step, area, mode: one entry per break; steps: where to evaluate (default: the
    distinct break steps, ascending).
    """
    at = checks.positive("total_area", total_area)
    st = _array("step", step, dtype=np.int64)
    a = _areas("area", area, len(st), "step")
    m = _modes(mode, len(st), "step")
    s = np.unique(st) if steps is None else _array("steps", steps, dtype=np.int64)
    order = np.argsort(st, kind="stable")
    where = np.searchsorted(st[order], s, side="right")

    def cum(w):
        c = np.concatenate(([0.0], np.cumsum(w[order])))
        return c[where] / at

    t, sh = cum(a * (m == BROKEN_TENSILE)), cum(a * (m == BROKEN_SHEAR))
    return DegreeSeries(s, t + sh, t, sh)


# ----- literal Eq. 13-16 ------------------------------------------------------------------
def cumulative_field(x, y, area, box, nx=100, ny=100):
    """The cumulative broken area f_D(x0, y0) = A_b(0 < x < x0, 0 < y < y0) (Eq. 13).

    Coordinates from the box's lower-left corner; the far faces are closed so that
    f_D(L_x, L_y) = A_b. Returns node coordinates xg (nx+1), yg (ny+1) and
    f[a, b] = f_D(xg[a], yg[b]).
    """
    b = box_of(box)
    xs = _array("x", x)
    ys, a = _array("y", y, len(xs)), _areas("area", area, len(xs))
    _inside(xs, ys, b)
    nx, ny = checks.positive_int("nx", nx), checks.positive_int("ny", ny)
    xg = np.linspace(0.0, b[2] - b[0], nx + 1)
    yg = np.linspace(0.0, b[3] - b[1], ny + 1)
    h, _, _ = np.histogram2d(xs - b[0], ys - b[1], bins=(xg, yg), weights=a)
    f = np.zeros((nx + 1, ny + 1))
    f[1:, 1:] = h.cumsum(0).cumsum(1)
    return xg, yg, f


def cumulative_gradient(xg, yg, f):
    """f_Di = ∂f_D/∂x_i (Eq. 14) by finite differences on the grid (central inside,
    one-sided at the faces); returns (∂f_D/∂x, ∂f_D/∂y), each shaped like f."""
    gx, gy = np.gradient(np.asarray(f, dtype=float), xg, yg)
    return gx, gy


def literal_gradient_vector_grid(xg, yg, f) -> np.ndarray:
    """Literal Eq. 15 on the grid: DD_i = ∫_V ∂f_D/∂x_i dV (trapezoidal rule over the
    finite-difference gradient). Converges to `literal_gradient_vector` as the grid is refined."""
    gx, gy = cumulative_gradient(xg, yg, f)
    return np.array([np.trapezoid(np.trapezoid(gx, xg, axis=0), yg),
                     np.trapezoid(np.trapezoid(gy, yg, axis=1), xg)])


def literal_gradient_vector(x, y, area, box) -> np.ndarray:
    """Literal Eq. 15 in closed form (the paper's gap: a measure of position).

    ∫_0^Lx ∫_0^Ly ∂f_D/∂x dy dx = ∫_0^Ly [f_D(L_x, y) − f_D(0, y)] dy = Σ_k A_k (L_y − y_k),
    so DD^literal = (A_b (L_y − ȳ), A_b (L_x − x̄)) with (x̄, ȳ) the area-weighted centroid of
    the breaks relative to the box corner. Cracks through one centre at any angle give the
    same vector.
    """
    b = box_of(box)
    xs = _array("x", x)
    ys, a = _array("y", y, len(xs)), _areas("area", area, len(xs))
    _inside(xs, ys, b)
    return np.array([np.sum(a * (b[3] - ys)), np.sum(a * (b[2] - xs))])


def literal_direction(vector) -> np.ndarray:
    """Literal Eq. 16: the literal gradient vector normalised (NaN for a zero vector)."""
    v = np.asarray(vector, dtype=float)
    n = np.linalg.norm(v)
    return v / n if n > 0 else np.full(2, np.nan)


# ----- crack clusters and penetration --------------------------------------------------------
@njit(cache=True)
def _union_find(a, b, n):
    parent = np.arange(n)
    for k in range(len(a)):
        p, q = a[k], b[k]
        while parent[p] != p:
            parent[p] = parent[parent[p]]
            p = parent[p]
        while parent[q] != q:
            parent[q] = parent[parent[q]]
            q = parent[q]
        if p != q:
            parent[max(p, q)] = min(p, q)
    root = np.empty(len(a), dtype=np.int64)
    for k in range(len(a)):
        p = a[k]
        while parent[p] != p:
            p = parent[p]
        root[k] = p
    return root


def crack_clusters(i, j, area=None, links=None) -> np.ndarray:
    """Cluster label per broken bond; broken bonds sharing a particle are connected, and
    with `links` = (p, q) (e.g. all bonds of the elastic state) also broken bonds whose
    particles are linked: a crack between two rows of discs breaks 'rungs' that share
    no particle, so without links a through-going crack falls apart into short pieces.

    i, j: particles of each broken bond. Labels are 0, 1, ... by decreasing broken area
    (by decreasing number of breaks without `area`; ties by first occurrence), so label 0
    is the largest cluster.
    """
    ii = _array("i", i, dtype=np.int64)
    jj = _array("j", j, len(ii), "i", dtype=np.int64)
    w = np.ones(len(ii)) if area is None else _areas("area", area, len(ii), "i")
    if len(ii) == 0:
        return np.zeros(0, dtype=np.int64)
    particles, inv = np.unique(np.concatenate((ii, jj)), return_inverse=True)
    m = len(ii)
    a, b = inv[:m], inv[m:]
    if links is not None:
        lp = _array("links[0]", links[0], dtype=np.int64)
        lq = _array("links[1]", links[1], len(lp), "links[0]", dtype=np.int64)
        sp = np.searchsorted(particles, lp).clip(max=len(particles) - 1)
        sq = np.searchsorted(particles, lq).clip(max=len(particles) - 1)
        both = (particles[sp] == lp) & (particles[sq] == lq)
        a, b = np.concatenate((a, sp[both])), np.concatenate((b, sq[both]))
    root = _union_find(a, b, len(particles))[:m]
    _, first, lab = np.unique(root, return_index=True, return_inverse=True)
    size = np.bincount(lab, weights=w)
    count = np.bincount(lab)
    order = np.lexsort((first, -count, -size))
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return rank[lab]


class Penetration(NamedTuple):
    penetration: np.ndarray   # extent / L per axis of the largest cluster
    through_going: np.ndarray  # bool per axis: some cluster touches both faces normal to it
    breaks: int               # number of breaks in the largest cluster
    area: float               # broken area of the largest cluster
    members: np.ndarray       # bool per break: in the largest cluster
    clusters: int             # number of clusters
    cut: bool = False         # some cluster cuts across the specimen (see penetration)
    cutting: np.ndarray = np.zeros(0, bool)  # bool per break: in a through-going or cutting cluster


def _cuts(labels, i, j, px, py, r, box, tol):
    """Per cluster: through-going flags (clusters, 2), and whether it cuts across: it is
    through-going or joins two adjacent faces at discs at least the short side less 2 tol
    apart."""
    n = int(labels.max()) + 1
    x0, y0, x1, y1 = box
    short = min(x1 - x0, y1 - y0) - 2.0 * tol
    lab, p = np.unique(np.stack((np.concatenate((labels, labels)), np.concatenate((i, j)))), axis=1)
    at = np.stack((px[p] - r[p] <= x0 + tol, py[p] - r[p] <= y0 + tol,
                   px[p] + r[p] >= x1 - tol, py[p] + r[p] >= y1 - tol))  # left, bottom, right, top
    hit = np.zeros((4, n), bool)
    for f in range(4):
        hit[f, lab[at[f]]] = True
    through = np.stack((hit[0] & hit[2], hit[1] & hit[3]), axis=1)
    cuts = through.any(1)
    for c in np.flatnonzero((hit.sum(0) >= 2) & ~cuts):  # two adjacent faces
        sel = lab == c
        pts = [np.stack((px[p[sel & at[f]]], py[p[sel & at[f]]]), 1) for f in range(4) if hit[f, c]]
        for a in range(len(pts)):
            for b in range(a + 1, len(pts)):
                gap = pts[a][:, None, :] - pts[b][None, :, :]
                cuts[c] |= np.sqrt((gap ** 2).sum(-1)).min() >= short
    return through, cuts


def penetration(i, j, px, py, r, box, area=None, *, tol=None, links=None) -> Penetration:
    """Penetration DD_i of the largest crack cluster (the project's reading of Eq. 15).

    DD_i = (max − min over the cluster's particles of p_i ± r) / L_i, 1 for a crack that
    runs face to face. A cluster touches a face where one of its discs comes within `tol`
    (default: one mean particle diameter) of it. Through-going along i: some cluster (not
    only the largest) touches both faces normal to i. `cut`: some cluster is through-going
    or joins two adjacent faces at discs at least the short side min(L_x, L_y) less 2 tol
    apart: the classic single shear fracture of a compression test, which runs from an end
    face out through a lateral face and cuts the specimen in two, but not a chip off a corner.
    """
    pxa = _array("px", px)
    pya, ra = _array("py", py, len(pxa), "px"), _areas("r", r, len(pxa), "px")
    ii = _indices("i", i, None, len(pxa))
    jj = _indices("j", j, len(ii), len(pxa), "i")
    b = box_of(box)
    tol = 2.0 * float(ra.mean()) if tol is None else checks.non_negative("tol", tol)
    w = np.ones(len(ii)) if area is None else _areas("area", area, len(ii), "i")
    if len(ii) == 0:
        return Penetration(np.zeros(2), np.zeros(2, bool), 0, 0.0, np.zeros(0, bool), 0, False, np.zeros(0, bool))
    labels = crack_clusters(ii, jj, w, links)
    members = labels == 0
    p = np.unique(np.concatenate((ii[members], jj[members])))
    lo = np.array([np.min(pxa[p] - ra[p]), np.min(pya[p] - ra[p])])
    hi = np.array([np.max(pxa[p] + ra[p]), np.max(pya[p] + ra[p])])
    L = np.array([b[2] - b[0], b[3] - b[1]])
    through, cuts = _cuts(labels, ii, jj, pxa, pya, ra, b, tol)
    return Penetration((hi - lo) / L, through.any(0), int(members.sum()), float(w[members].sum()),
                       members, int(labels.max()) + 1, bool(cuts.any()), cuts[labels])


# ----- direction and fabric ----------------------------------------------------------------------
class Axis(NamedTuple):
    direction: np.ndarray  # unit vector of the major principal axis, u_y >= 0
    angle_deg: float       # its angle to x in [0, 180)
    anisotropy: float      # 1 − λ_min/λ_max (0 isotropic, 1 a line)


def principal_axis(tensor) -> Axis:
    """Major principal axis of a symmetric 2×2 tensor (NaN where it is zero)."""
    t = np.asarray(tensor, dtype=float)
    lam, vec = np.linalg.eigh(0.5 * (t + t.T))
    if not lam[1] > 0:
        return Axis(np.full(2, np.nan), math.nan, math.nan)
    u = vec[:, 1]
    if u[1] < 0 or (u[1] == 0 and u[0] < 0):
        u = -u
    angle = math.degrees(math.atan2(u[1], u[0])) % 180.0
    return Axis(u, angle, 1.0 - max(lam[0], 0.0) / lam[1])


def break_covariance(x, y, area) -> np.ndarray:
    """Area-weighted covariance C = Σ A_k (p_k − p̄)⊗(p_k − p̄) / Σ A_k of break positions."""
    xs = _array("x", x)
    ys, a = _array("y", y, len(xs)), _areas("area", area, len(xs))
    if not a.sum() > 0:
        return np.zeros((2, 2))
    p = np.stack((xs, ys))
    d = p - (p @ a / a.sum())[:, None]
    return (d * a) @ d.T / a.sum()


def crack_direction(x, y, area) -> Axis:
    """Direction of a crack field: principal axis of the break covariance (mod 180°)."""
    return principal_axis(break_covariance(x, y, area))


def band_angle(x, y, area, width, *, step_deg=0.5) -> float:
    """Angle to x in [0, 180) of the strongest straight band of breaks (a Hough transform):
    for each trial angle t the breaks are binned by their distance s = -x sin t + y cos t
    to a line at angle t, in strips of `width`; the angle whose fullest strip holds the
    most broken area wins. Unlike the covariance axis it picks one band of an X pattern
    of conjugate bands (the covariance axis of an X lies between them)."""
    xs = _array("x", x)
    ys, a = _array("y", y, len(xs)), _areas("area", area, len(xs))
    w = checks.positive("width", width)
    if len(xs) == 0:
        return float("nan")
    best, best_t = -1.0, 0.0
    for t in np.radians(np.arange(0.0, 180.0, checks.positive("step_deg", step_deg))):
        s = -xs * np.sin(t) + ys * np.cos(t)
        for shift in (0.0, 0.5):  # two strip offsets: a band on a strip border still counts
            score = np.bincount(np.floor(s / w + shift - s.min() / w).astype(np.int64), weights=a).max()
            if score > best:
                best, best_t = score, t
    return float(np.degrees(best_t))


def axis_distance(a, b) -> float:
    """Angle [deg] between two orientations a and b (lines, so modulo 180°), in [0, 90]."""
    d = abs(a - b) % 180.0
    return float(min(d, 180.0 - d))


def bond_normals(i, j, px, py):
    """Unit normals n = (p_j − p_i)/|p_j − p_i| of bonds (i, j) from particle positions."""
    pxa = _array("px", px)
    pya = _array("py", py, len(pxa), "px")
    ii = _indices("i", i, None, len(pxa))
    jj = _indices("j", j, len(ii), len(pxa), "i")
    dx, dy = pxa[jj] - pxa[ii], pya[jj] - pya[ii]
    d = np.hypot(dx, dy)
    if np.any(d <= 0):
        k = int(np.argmin(d))
        raise InputError(f"bond {k}: particles {ii[k]} and {jj[k]} coincide, allowed: distinct centres")
    return dx / d, dy / d


def fabric_tensor(nx, ny, area=None) -> np.ndarray:
    """Crack-orientation fabric F = Σ A_k n_k⊗n_k / Σ A_k (trace 1; I/2 when isotropic)."""
    n1 = _array("nx", nx)
    n2 = _array("ny", ny, len(n1), "nx")
    a = np.ones(len(n1)) if area is None else _areas("area", area, len(n1), "nx")
    if not a.sum() > 0:
        return np.zeros((2, 2))
    nrm = np.hypot(n1, n2)
    if np.any(nrm <= 0):
        raise InputError(f"normal {int(np.argmin(nrm))} is zero, allowed: non-zero vectors")
    n = np.stack((n1 / nrm, n2 / nrm))
    return (n * a) @ n.T / a.sum()


def rose(nx, ny, area=None, bins=18):
    """Rose histogram of normal orientations over [0°, 180°) (n and −n are one orientation).

    Returns bin edges [deg] (bins+1) and per bin the area (counts without `area`);
    mirror by +180° for a full-circle plot.
    """
    n1 = _array("nx", nx)
    n2 = _array("ny", ny, len(n1), "nx")
    a = np.ones(len(n1)) if area is None else _areas("area", area, len(n1), "nx")
    bins = checks.positive_int("bins", bins)
    theta = np.degrees(np.arctan2(n2, n1)) % 180.0
    edges = np.linspace(0.0, 180.0, bins + 1)
    h, _ = np.histogram(theta, bins=edges, weights=a)
    return edges, h


# ----- everything at once -------------------------------------------------------------------------
def _num(v):
    v = float(v)
    return v if math.isfinite(v) else None


def fracture_state(*, bond_area, x, y, area, mode, i, j, px, py, r, box=None,
                   tol=None, bins=18, links=None) -> dict:
    """All fracture indices as JSON-able numbers (None where undefined, e.g. no breaks).

    bond_area: A_c of every bond of the elastic state; x, y, area, mode, i, j: per break
    its position, area, mode (1 tensile, 2 shear) and particles; px, py, r: particles
    (normals and cluster extents use these positions); box: the specimen box (default:
    the bounding box of the particle discs); tol: through-going tolerance (default one
    mean diameter); bins: rose bins over [0°, 180°); links: particle pairs that connect
    cracks (see crack_clusters; fracture_state_of passes all bonds).

    `direction` and `cluster_angle_deg` belong to the largest cluster, `crack_angle_deg`
    to all breaks (diffuse damage over a slender specimen biases the latter to its long
    axis); `band_angle_deg` (all breaks) and `cluster_band_angle_deg` are the strongest
    straight band (band_angle, strips of two mean diameters); `fabric_angle_deg` is the
    mean micro-crack normal.
    """
    at = checks.positive("total bond area A_t", _areas("bond_area", bond_area).sum())
    xs = _array("x", x)
    n = len(xs)
    ys, a, m = _array("y", y, n), _areas("area", area, n), _modes(mode, n)
    pxa = _array("px", px)
    pya, ra = _array("py", py, len(pxa), "px"), _areas("r", r, len(pxa), "px")
    ii, jj = _indices("i", i, n, len(pxa)), _indices("j", j, n, len(pxa))
    b = box_of(box if box is not None else
               (np.min(pxa - ra), np.min(pya - ra), np.max(pxa + ra), np.max(pya + ra)))
    pen = penetration(ii, jj, pxa, pya, ra, b, a, tol=tol, links=links)
    cluster = crack_direction(xs[pen.members], ys[pen.members], a[pen.members])
    allb = crack_direction(xs, ys, a)
    nx, ny = bond_normals(ii, jj, pxa, pya)
    fab = principal_axis(fabric_tensor(nx, ny, a))
    edges, hist = rose(nx, ny, a, bins)
    lit = literal_gradient_vector(xs, ys, a, b)
    t, s = a[m == BROKEN_TENSILE].sum() / at, a[m == BROKEN_SHEAR].sum() / at
    return {
        "total_area": float(at),
        "broken_area": float(a.sum()),
        "fracture_degree": float(t + s),
        "fracture_degree_tensile": float(t),
        "fracture_degree_shear": float(s),
        "penetration": [float(v) for v in pen.penetration],
        "through_going": [bool(v) for v in pen.through_going],
        "cut": pen.cut,
        "n_breaks": n,
        "n_clusters": pen.clusters,
        "largest_cluster_breaks": pen.breaks,
        "largest_cluster_area": pen.area,
        "direction": [_num(v) for v in cluster.direction],
        "cluster_angle_deg": _num(cluster.angle_deg),
        "cluster_anisotropy": _num(cluster.anisotropy),
        "crack_direction": [_num(v) for v in allb.direction],
        "crack_angle_deg": _num(allb.angle_deg),
        "crack_anisotropy": _num(allb.anisotropy),
        "band_angle_deg": _num(band_angle(xs, ys, a, 4.0 * float(ra.mean()))) if n else None,
        "cluster_band_angle_deg": _num(band_angle(xs[pen.members], ys[pen.members], a[pen.members],
                                                  4.0 * float(ra.mean()))) if n else None,
        "cut_band_angle_deg": _num(band_angle(xs[pen.cutting], ys[pen.cutting], a[pen.cutting],
                                              4.0 * float(ra.mean()))) if pen.cut else None,
        "fabric_direction": [_num(v) for v in fab.direction],
        "fabric_angle_deg": _num(fab.angle_deg),
        "fabric_anisotropy": _num(fab.anisotropy),
        "rose_edges_deg": [float(v) for v in edges],
        "rose_area": [float(v) for v in hist],
        "literal_gradient_vector": [float(v) for v in lit],
        "literal_direction": [_num(v) for v in literal_direction(lit)],
        "box": list(b),
    }


def fracture_state_of(sim, box=None, *, reference=False, **kwargs) -> dict:
    """`fracture_state` of a Simulation: its bonds, its break record, current positions
    (reference=True: the positions of the elastic state, sim.q0, so that the extent of a
    crack cluster is that of the material it runs through, not of fragments pushed out)."""
    rec = sim.breaks()
    q = sim.q0 if reference else sim.q
    return fracture_state(bond_area=sim.bonds.area, x=rec.x, y=rec.y, area=rec.area,
                          mode=rec.mode, i=sim.bonds.i[rec.bond], j=sim.bonds.j[rec.bond],
                          px=q[0], py=q[1], r=sim.r, box=box,
                          links=(sim.bonds.i, sim.bonds.j), **kwargs)
