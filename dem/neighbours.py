"""Neighbour search: every disc pair within a surface-gap tolerance, by a cell list.

The surface gap of discs i, j is g_ij = d_ij − r_i − r_j (d_ij: centre distance);
overlapping discs have g_ij < 0. ``pairs_within`` returns all pairs with
g_ij ≤ gap. It serves bond installation (gap = bond tolerance) and contact
candidate search (gap = skin).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from brittle.checks import InputError, in_range


def as_discs(x, y, r):
    """Return x, y, r as contiguous float64 1-D arrays of one length; r > 0, all finite."""
    arrays = []
    for name, a in (("x", x), ("y", y), ("r", r)):
        a = np.ascontiguousarray(a, dtype=np.float64)
        if a.ndim != 1:
            raise InputError(f"{name} has shape {a.shape}; a 1-D array is required")
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise InputError(f"{name}[{bad[0]}]={float(a[bad[0]])!r} must be a finite number")
        arrays.append(a)
    x, y, r = arrays
    if not (x.size == y.size == r.size):
        raise InputError(f"x, y, r have lengths {x.size}, {y.size}, {r.size}; they must be equal")
    bad = np.flatnonzero(r <= 0.0)
    if bad.size:
        raise InputError(f"r[{bad[0]}]={float(r[bad[0]])!r} must be > 0 (radii are positive)")
    return x, y, r


@njit(cache=True)
def pairs_kernel(x, y, r, gap, skip_ptr, skip_j):
    """All pairs i < j with d_ij − r_i − r_j ≤ gap, sorted by (i, j), except the pairs
    (i, skip_j[skip_ptr[i]:skip_ptr[i + 1]]) (each i's excluded partners j > i, sorted;
    skip_ptr of zeros excludes none).

    Cell list with cell size h ≥ 2·r_max + gap: a qualifying pair has
    d_ij ≤ r_i + r_j + gap ≤ h, so it lies in the same or an adjacent cell.
    One pass over each disc's 3×3 cell block (partners j > i appended, then
    insertion-sorted, then merged against the excluded partners) gives O(N)
    work. Serial on purpose: callable from other kernels (a cached kernel
    calling a parallel one can crash Numba's thread start-up).
    """
    n = x.size
    empty = np.empty(0, dtype=np.int64)
    if n < 2:
        return empty, empty.copy()
    reach = 2.0 * r.max() + gap
    if reach < 0.0:
        return empty, empty.copy()
    xmin, xmax, ymin, ymax = x.min(), x.max(), y.min(), y.max()
    spanx, spany = xmax - xmin, ymax - ymin
    h = max(reach, 1e-12 * (spanx + spany + r.max()))
    nx = int(spanx / h) + 1
    ny = int(spany / h) + 1
    while nx * ny > 4 * n + 16:  # sparse sets: coarser cells keep memory O(N)
        h *= 2.0
        nx = int(spanx / h) + 1
        ny = int(spany / h) + 1
    cx = np.empty(n, dtype=np.int64)
    cy = np.empty(n, dtype=np.int64)
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for i in range(n):
        cx[i] = min(int((x[i] - xmin) / h), nx - 1)
        cy[i] = min(int((y[i] - ymin) / h), ny - 1)
        start[cx[i] * ny + cy[i] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cx[i] * ny + cy[i]
        order[fill[c]] = i
        fill[c] += 1
    xs, ys, rs = x[order], y[order], r[order]  # cell-ordered copies: contiguous reads

    pi = np.empty(4 * n + 16, dtype=np.int64)
    pj = np.empty(4 * n + 16, dtype=np.int64)
    m = 0
    for i in range(n):
        xi, yi, ri = x[i], y[i], r[i]
        ylo, yhi = max(cy[i] - 1, 0), min(cy[i] + 1, ny - 1)
        x0, x1 = max(cx[i] - 1, 0), min(cx[i] + 2, nx)
        need = m
        for ax in range(x0, x1):
            need += start[ax * ny + yhi + 1] - start[ax * ny + ylo]
        if need > pi.size:  # grow geometrically: amortised O(1) per pair
            cap = max(2 * pi.size, need)
            pi2 = np.empty(cap, dtype=np.int64)
            pj2 = np.empty(cap, dtype=np.int64)
            pi2[:m] = pi[:m]
            pj2[:m] = pj[:m]
            pi, pj = pi2, pj2
        a = m
        for ax in range(x0, x1):
            # cells (ax, ylo..yhi) are consecutive in the cell order: one run of discs
            for s in range(start[ax * ny + ylo], start[ax * ny + yhi + 1]):
                # branch-free (the outcome is unpredictable): every candidate is written at
                # m, which only a pair within the gap advances (need bounds the writes)
                j = order[s]
                dx = xs[s] - xi
                dy = ys[s] - yi
                d2 = dx * dx + dy * dy
                lim = ri + rs[s] + gap
                pj[m] = j
                m += (j > i) & (lim >= 0.0) & (d2 <= lim * lim * (1.0 + 1e-12)) & (math.sqrt(d2) - ri - rs[s] <= gap)
        for s in range(a + 1, m):  # insertion sort of i's few partners
            v = pj[s]
            t = s - 1
            while t >= a and pj[t] > v:
                pj[t + 1] = pj[t]
                t -= 1
            pj[t + 1] = v
        t, t1 = skip_ptr[i], skip_ptr[i + 1]
        if t < t1:  # drop the excluded partners: a merge of two sorted lists
            kept = a
            for s in range(a, m):
                while t < t1 and skip_j[t] < pj[s]:
                    t += 1
                if t < t1 and skip_j[t] == pj[s]:
                    continue
                pj[kept] = pj[s]
                kept += 1
            m = kept
        pi[a:m] = i
    return pi[:m].copy(), pj[:m].copy()


NO_SKIP = np.empty(0, dtype=np.int64)


def skip_lists(i, j, n: int):
    """The excluded pairs (i, j) of n discs (either order) as pairs_kernel takes them:
    (skip_ptr, skip_j), each disc's partners above it, sorted."""
    i, j = np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64)
    if i.shape != j.shape or i.ndim != 1:
        raise InputError(f"skip pairs: i and j have shapes {i.shape} and {j.shape}; two 1-D arrays of one length "
                         "are required")
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    bad = np.flatnonzero((lo < 0) | (hi >= n) | (lo == hi))
    if bad.size:
        k = bad[0]
        raise InputError(f"skip pair {k} = ({int(i[k])}, {int(j[k])}): indices must be two different discs "
                         f"in 0 ... {n - 1}")
    keys = np.sort(lo * n + hi)
    return np.searchsorted(keys // n, np.arange(n + 1)).astype(np.int64), keys % n


def pairs_within(x, y, r, gap, skip=None):
    """Pairs (i, j), i < j, int64, sorted by (i, j), with surface gap d_ij − r_i − r_j ≤ gap,
    less the pairs of `skip` (skip_lists(i, j, n), e.g. of the bonds).

    ``gap`` may be negative (only pairs overlapping by more than −gap) or positive
    (a tolerance or a skin). O(N) by a cell list of cell size ≥ 2·r_max + gap.
    """
    x, y, r = as_discs(x, y, r)
    gap = in_range("gap", gap, -math.inf, math.inf)
    skip_ptr, skip_j = skip if skip is not None else (np.zeros(x.size + 1, dtype=np.int64), NO_SKIP)
    if skip_ptr.size != x.size + 1:
        raise InputError(f"skip lists are for {skip_ptr.size - 1} discs; {x.size} given")
    if skip_ptr[0] != 0 or skip_ptr[-1] != skip_j.size or np.any(np.diff(skip_ptr) < 0):
        raise InputError("skip lists are not of skip_lists(): pointers must rise from 0 to the partner count")
    return pairs_kernel(x, y, r, gap, skip_ptr, skip_j)
