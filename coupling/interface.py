"""Particle-platen interface: discs against the platens' faces (polylines of FE nodes).

A face is a polyline of nodes ordered by x; its unit normal n points into the specimen
(sign +1: n = (-e_y, e_x) for the edge direction e, the bottom platen's top face;
sign -1: the top platen's bottom face). For disc p over edge (a, b) at the parameter s
of its foot point: gap g = (x_p - x_a).n - r_p, opening delta = g - g0 (g0: the gap at
installation, so the interface starts stress-free like the bonds), tangential slip
increment dus = [(v_p - v_e).t - r_p w_p] dt with t = z x n and v_e = (1-s) v_a + s v_b.
Spring stiffness (docs/theory.md, 'Conventions'): kn = E A / r with A = 2 r t, i.e. kn = 2 E t; ks = (G/E) kn.
Kinds: 'frictionless' (compression only, no tangential force), 'frictional' (compression
only, Coulomb cap mu Fn), 'bonded' (tension and shear springs, never released).
Forces: on the disc F = Fn n + Fs t with Fn = -kn delta, Fs = -ks us, moment -r_p Fs;
on the nodes -(1-s) F and -s F (linear shape functions: consistent nodal forces).
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from brittle.dem.kernels import FAST, coulomb_cap, slip_loss

KINDS = ("frictionless", "frictional", "bonded")
MAX_FRICTION = 10.0  # the largest interface mu (a scene file's [interface] friction, --platen-friction)
FRICTIONLESS, FRICTIONAL, BONDED = range(3)
# slots of the interface ledger
U_IFACE, D_IFACE, SUM_IFACE_FORCE = range(3)
# the interface contacts as the kernel takes them: the platens' faces (node ranges, normal
# signs, reference node positions, owning DOF node) and per contact its disc, face,
# installation gap, shear displacement, stiffnesses and kind
Interface = namedtuple("Interface", "face_start face_sign fX0 fowner p face g0 us kn ks kind")


@njit(inline="always", **FAST)
def _node(fX0, fowner, pq, pq0, a):
    o = fowner[a]
    return fX0[0, a] + pq[0, o] - pq0[0, o], fX0[1, a] + pq[1, o] - pq0[1, o]


@njit(inline="always", **FAST)
def locate(x, y, lo, hi, sign, fX0, fowner, pq, pq0):
    """Edge under point (x, y) on the face with nodes lo..hi-1 (binary search in x) and
    its frame: returns node slots a, b, parameter s in [0, 1], normal (nx, ny), gap-
    distance (x - x_a).n."""
    a_lo = lo
    a_hi = hi - 2
    while a_lo < a_hi:
        mid = (a_lo + a_hi + 1) // 2
        xm, _ = _node(fX0, fowner, pq, pq0, mid)
        if xm <= x:
            a_lo = mid
        else:
            a_hi = mid - 1
    a = a_lo
    b = a + 1
    xa, ya = _node(fX0, fowner, pq, pq0, a)
    xb, yb = _node(fX0, fowner, pq, pq0, b)
    ex = xb - xa
    ey = yb - ya
    le = np.sqrt(ex * ex + ey * ey)
    ex /= le
    ey /= le
    s = ((x - xa) * ex + (y - ya) * ey) / le
    s = min(1.0, max(0.0, s))
    nx = -ey * sign
    ny = ex * sign
    return a, b, s, nx, ny, (x - xa) * nx + (y - ya) * ny


@njit(**FAST)
def interface_forces(q, v, f, r, pq, pq0, pv, pf, I, mu, dt, out):
    """Add the forces of the interface contacts I (Interface) to the discs (f) and the
    platen DOFs (pf); out = [stored energy, dissipated by friction (accumulated), sum of
    |Fn| + |Fs|]."""
    face_start, face_sign, fX0, fowner = I.face_start, I.face_sign, I.fX0, I.fowner
    cp, cf, g0, us, kn, ks, kinds = I.p, I.face, I.g0, I.us, I.kn, I.ks, I.kind
    u = 0.0
    lost = 0.0
    fsum = 0.0
    for c in range(cp.shape[0]):
        p = cp[c]
        face = cf[c]
        kind = kinds[c]
        a, b, s, nx, ny, dist = locate(q[0, p], q[1, p], face_start[face], face_start[face + 1],
                                       face_sign[face], fX0, fowner, pq, pq0)
        delta = dist - r[p] - g0[c]
        oa = fowner[a]
        ob = fowner[b]
        tx = -ny
        ty = nx
        vex = (1.0 - s) * pv[0, oa] + s * pv[0, ob]
        vey = (1.0 - s) * pv[1, oa] + s * pv[1, ob]
        su = us[c] + ((v[0, p] - vex) * tx + (v[1, p] - vey) * ty - r[p] * v[2, p]) * dt
        if kind != BONDED and delta >= 0.0:  # open: the shear energy it stored is released
            lost += slip_loss(ks[c], us[c], su, 0.0) if kind == FRICTIONAL else 0.0
            us[c] = 0.0
            continue
        fn = -kn[c] * delta
        fs = 0.0
        if kind == FRICTIONLESS:
            su = 0.0
        else:
            if kind == FRICTIONAL:
                su, slip = coulomb_cap(ks[c], us[c], su, mu * fn)
                lost += slip
            fs = -ks[c] * su
        us[c] = su
        u += 0.5 * (kn[c] * delta * delta + ks[c] * su * su)
        fx = fn * nx + fs * tx
        fy = fn * ny + fs * ty
        f[0, p] += fx
        f[1, p] += fy
        f[2, p] -= r[p] * fs
        pf[0, oa] -= (1.0 - s) * fx
        pf[1, oa] -= (1.0 - s) * fy
        pf[0, ob] -= s * fx
        pf[1, ob] -= s * fy
        fsum += abs(fn) + abs(fs)
    out[U_IFACE] = u
    out[D_IFACE] += lost
    out[SUM_IFACE_FORCE] = fsum


@njit(**FAST)
def contact_frames(q, cp, cf, face_start, face_sign, fX0, fowner, pq, pq0):
    """Edge nodes a, b, foot parameter s, normal n and distance (x - x_a).n of every contact."""
    m = cp.shape[0]
    a = np.empty(m, np.int64)
    b = np.empty(m, np.int64)
    s = np.empty(m)
    nx = np.empty(m)
    ny = np.empty(m)
    dist = np.empty(m)
    for c in range(m):
        p = cp[c]
        face = cf[c]
        a[c], b[c], s[c], nx[c], ny[c], dist[c] = locate(
            q[0, p], q[1, p], face_start[face], face_start[face + 1], face_sign[face], fX0, fowner, pq, pq0)
    return a, b, s, nx, ny, dist


def candidates(x, y, r, faces, gap):
    """Discs whose centre lies over a face's x-range within r + gap of it (faces are
    near-horizontal polylines): (particle, face) index arrays.
    faces: list of (X (2, m) node positions ordered by x, sign)."""
    cp, cf = [], []
    for k, (X, sign) in enumerate(faces):
        inside = (x >= X[0, 0]) & (x <= X[0, -1])
        dist = (y - np.interp(x, X[0], X[1])) * sign - r
        hit = np.flatnonzero(inside & (dist <= gap) & (dist > -r))
        cp.append(hit)
        cf.append(np.full(hit.size, k))
    return np.concatenate(cp).astype(np.int64), np.concatenate(cf).astype(np.int64)
