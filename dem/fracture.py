"""Fracture energy at bond breaks: the paper's kinetic-energy correction with a bank,
and the linear-softening bond (paper.md section 3, theory-notes 'Energy of a breaking bond').

Correction (per break, on request): the residual dE = G_f A_c - E_r (E_r: elastic energy
the break released) is charged to fracture dissipation at once. dE > 0 is taken from the
kinetic energy of the pair and its bonded neighbours relative to their common centre-of-
mass velocity V (velocities scaled as V + lam (v - V): momentum kept); what they lack is
banked (ledger BANK = -owed) and taken as kinetic energy appears. dE < 0 is given back
as an equal-and-opposite impulse J along the released bond force d (unit, on i): -J d on
i and +J d on j, the recoil of the two sides away from the crack, with
J (v_j - v_i).d + J^2 (1/m_i + 1/m_j)/2 = |dE|. Energies use the synchronous velocities
v_n = v_(n-1/2) + dt F/(2m), so the leapfrog kinetic energy 1/2 m v_(n-1/2) v_(n+1/2)
changes by exactly the booked amount (without damping).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from dem.layout import BANK, D_FRAC, EV_FX, EV_FY, EV_MI, EV_MJ, EV_RELEASED, FAST

GROUP_MAX = 64


@njit(inline="always", **FAST)
def softening_update(dn, w, kn, area, sigma_t, gf):
    """Cohesive bond with plastic opening w: Fn = kn (dn - w); w grows on the envelope
    T(w) A = sigma_t A (1 - w/w_f), w_f = 2 G_f/sigma_t, so that the area under the
    envelope is G_f A. Returns (Fn, w, energy dissipated in this update, separated)."""
    wf = 2.0 * gf / sigma_t
    fn = kn * (dn - w)
    if fn <= area * sigma_t * (1.0 - w / wf):
        return fn, w, 0.0, False
    denom = kn - area * sigma_t / wf
    w_new = (kn * dn - area * sigma_t) / denom if denom > 0.0 else wf  # denom <= 0: snap-back
    if w_new >= wf:
        w_new = wf
    dissipated = area * sigma_t * (1.0 - 0.5 * (w + w_new) / wf) * (w_new - w)
    return kn * (dn - w_new), w_new, dissipated, w_new >= wf


@njit(**FAST)
def release_consistency(k0, ev_int, ev_flt, ev_count, v, fixed, dt, bi, bj, ledger):
    """Book what a break releases as the leapfrog sees it. A bond that breaks at x_n is
    released at x_n, so free DOFs never feel its force F_r there: the kinetic energy
    changed over the last interval by the work of the forces without it, and the energy
    that vanished is U(x_n) + 1/2 F_r . dx_(n-1/2) over the free DOFs of the pair
    (supported DOFs account F_r in the boundary work). Adjusts the events since k0."""
    for k in range(k0, ev_count[0]):
        b = ev_int[k, 0]
        i = bi[b]
        j = bj[b]
        adj = 0.0
        for c in range(3):
            fi = ev_flt[k, EV_FX] if c == 0 else (ev_flt[k, EV_FY] if c == 1 else ev_flt[k, EV_MI])
            fj = -ev_flt[k, EV_FX] if c == 0 else (-ev_flt[k, EV_FY] if c == 1 else ev_flt[k, EV_MJ])
            if not fixed[c, i]:
                adj += 0.5 * fi * dt * v[c, i]
            if not fixed[c, j]:
                adj += 0.5 * fj * dt * v[c, j]
        ev_flt[k, EV_RELEASED] += adj
        ledger[D_FRAC] += adj


@njit(inline="always", **FAST)
def _sync(v, f, fext, m, g, k, p, dt):
    return v[k, p] + 0.5 * dt * (f[k, p] + fext[k, p] + m[k, p] * g) / m[k, p]


@njit(inline="always", **FAST)
def _add(buf, n, p, fixed):
    """Append disc p to buf unless it is supported, already there, or buf is full."""
    if fixed[0, p] or fixed[1, p] or n >= GROUP_MAX:
        return n
    for a in range(n):
        if buf[a] == p:
            return n
    buf[n] = p
    return n + 1


@njit(**FAST)
def _group(b, bi, bj, state, adj_ptr, adj_bond, fixed, buf):
    """Free discs of bond b's pair and their intact-bond neighbours, into buf; their count."""
    n = 0
    for e in range(2):
        end = bi[b] if e == 0 else bj[b]
        n = _add(buf, n, end, fixed)
        for k in range(adj_ptr[end], adj_ptr[end + 1]):
            bb = adj_bond[k]
            if state[bb] == 0:
                n = _add(buf, n, bi[bb] + bj[bb] - end, fixed)
    return n


@njit(**FAST)
def _take_kinetic(buf, n, amount, v, f, fext, m, gx, gy, dt, drain):
    """Remove up to min(amount, drain * K_rel) of the group's kinetic energy relative to its
    centre-of-mass velocity; returns what was removed."""
    if n < 2:
        return 0.0
    M = 0.0
    Px = 0.0
    Py = 0.0
    for a in range(n):
        p = buf[a]
        M += m[0, p]
        Px += m[0, p] * _sync(v, f, fext, m, gx, 0, p, dt)
        Py += m[1, p] * _sync(v, f, fext, m, gy, 1, p, dt)
    Vx = Px / M
    Vy = Py / M
    krel = 0.0
    for a in range(n):
        p = buf[a]
        ux = _sync(v, f, fext, m, gx, 0, p, dt) - Vx
        uy = _sync(v, f, fext, m, gy, 1, p, dt) - Vy
        krel += 0.5 * m[0, p] * (ux * ux + uy * uy)
    take = min(amount, drain * krel)
    if take <= 0.0:
        return 0.0
    lam = np.sqrt(1.0 - take / krel)
    for a in range(n):
        p = buf[a]
        v[0, p] += (lam - 1.0) * (_sync(v, f, fext, m, gx, 0, p, dt) - Vx)
        v[1, p] += (lam - 1.0) * (_sync(v, f, fext, m, gy, 1, p, dt) - Vy)
    return take


@njit(**FAST)
def _give_impulse(i, j, dx, dy, energy, v, f, fext, m, fixed, gx, gy, dt):
    """Impulses -J d on i and +J d on j raising the pair's kinetic energy by `energy`
    (J from the quadratic in the module docstring); False when a disc is supported."""
    if fixed[0, i] or fixed[1, i] or fixed[0, j] or fixed[1, j]:
        return False
    norm = np.sqrt(dx * dx + dy * dy)
    if norm == 0.0:
        return False
    dx /= norm
    dy /= norm
    w = ((_sync(v, f, fext, m, gx, 0, j, dt) - _sync(v, f, fext, m, gx, 0, i, dt)) * dx
         + (_sync(v, f, fext, m, gy, 1, j, dt) - _sync(v, f, fext, m, gy, 1, i, dt)) * dy)
    a = 0.5 * (1.0 / m[0, i] + 1.0 / m[0, j])
    J = (-w + np.sqrt(w * w + 4.0 * a * energy)) / (2.0 * a)
    v[0, i] -= J * dx / m[0, i]
    v[1, i] -= J * dy / m[1, i]
    v[0, j] += J * dx / m[0, j]
    v[1, j] += J * dy / m[1, j]
    return True


@njit(**FAST)
def correct_breaks(k0, ev_int, ev_flt, ev_count, v, f, fext, m, fixed, gx, gy, dt,
                   bi, bj, area, state, gf, adj_ptr, adj_bond, owed, drain, ledger):
    """Apply the correction to the breaks recorded since event k0 (see module docstring)."""
    buf = np.empty(GROUP_MAX, np.int64)
    for k in range(k0, ev_count[0]):
        b = ev_int[k, 0]
        dE = gf[b] * area[b] - ev_flt[k, EV_RELEASED]
        ledger[D_FRAC] += dE
        if dE < 0.0:
            if not _give_impulse(bi[b], bj[b], ev_flt[k, EV_FX], ev_flt[k, EV_FY], -dE,
                                 v, f, fext, m, fixed, gx, gy, dt):
                ledger[D_FRAC] -= dE  # nothing could be given back: the surplus stays dissipated
        elif dE > 0.0:
            n = _group(b, bi, bj, state, adj_ptr, adj_bond, fixed, buf)
            taken = _take_kinetic(buf, n, dE, v, f, fext, m, gx, gy, dt, drain)
            owed[b] += dE - taken
            ledger[BANK] -= dE - taken


@njit(**FAST)
def drain_bank(v, f, fext, m, fixed, gx, gy, dt, bi, bj, state, adj_ptr, adj_bond, owed, drain, ledger):
    """Take owed fracture energy from the kinetic energy that has appeared since."""
    buf = np.empty(GROUP_MAX, np.int64)
    for b in range(owed.shape[0]):
        if owed[b] > 0.0:
            n = _group(b, bi, bj, state, adj_ptr, adj_bond, fixed, buf)
            taken = _take_kinetic(buf, n, owed[b], v, f, fext, m, gx, gy, dt, drain)
            owed[b] -= taken
            ledger[BANK] += taken
