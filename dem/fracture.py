"""Fracture energy at bond breaks: the paper's kinetic-energy correction with a bank,
and the linear-softening bond (the paper's section 3; docs/theory.md, 'Fracture energy').

Correction (per break, on request): the residual dE = G_f A_c - E_r (E_r: elastic energy
the break released) is charged to fracture dissipation at once. dE > 0 is taken from the
kinetic energy of the pair and its bonded neighbours relative to their common centre-of-
mass velocity V (velocities scaled as V + lam (v - V): momentum kept); what they lack is
banked (ledger BANK = -owed) and taken as kinetic energy appears. dE < 0 is given back
as an equal-and-opposite impulse J along the released bond force d (unit, on i): -J d on
i and +J d on j, the recoil of the two sides away from the crack, with
J (v_j - v_i).d + J^2 (1/m_i + 1/m_j)/2 = |dE| (a supported component takes no share:
_give_impulse). Energies use the synchronous velocities
v_n = v_(n-1/2) + dt F/(2m), so the leapfrog kinetic energy 1/2 m v_(n-1/2) v_(n+1/2)
changes by exactly the booked amount (without damping).

Softening bond (always): its envelope dissipates G_f A_c on the way to w_f, so what its
tensile separation still releases, E_r (the overshoot 1/2 kn (dn - w_f)^2 of the step
that crossed w_f, its shear spring, and release_consistency's share), is an artefact of
the time step; it is given back whole by the same impulse (dE = -E_r, either sign:
J < 0 brakes the opening pair when E_r < 0), so that each separated bond dissipates
G_f A_c exactly: softening dissipation + E_r - returned = G_f A_c. Its shear breaks stay
brittle (released, not corrected: the correction is for the brittle bond only).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from brittle.dem.bonds import BROKEN_TENSILE
from brittle.dem.layout import BANK, D_FRAC, EV_FX, EV_FY, EV_MI, EV_MJ, EV_RELEASED, FAST, SOFTENING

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
def separation_kink(q, v, dt, i, j, L0, kn, w0, wf, fr, dissipated):
    """What the leapfrog's trapezoid misses in the step in which a softening bond crosses
    w_f: it credits the plastic increment w_f - w0 of the step with the mean force
    1/2 (F_(n-1) + F_r) (F_(n-1) = kn (dn_(n-1) - w0) at x_(n-1) = x_n - dt v_(n-1/2), F_r
    the bond force at x_n, whose release release_consistency books), the envelope with
    `dissipated`. Returns dissipated - 1/2 (F_(n-1) + F_r) (w_f - w0), to be taken off the
    release so that the release plus `dissipated` is what the step really lost (zero on the
    envelope's straight parts; at w_f it grows with the overshoot)."""
    dx = q[0, j] - dt * v[0, j] - q[0, i] + dt * v[0, i]
    dy = q[1, j] - dt * v[1, j] - q[1, i] + dt * v[1, i]
    f_prev = kn * (np.sqrt(dx * dx + dy * dy) - L0 - w0)
    return dissipated - 0.5 * (f_prev + fr) * (wf - w0)


@njit(**FAST)
def release_consistency(k0, EV, P, BC, dt, B, ledger):
    """Book what a break releases as the leapfrog sees it. A bond that breaks at x_n is
    released at x_n, so free DOFs never feel its force F_r there: the kinetic energy
    changed over the last interval by the work of the forces without it, and the energy
    that vanished is U(x_n) + 1/2 F_r . dx_(n-1/2) over the free DOFs of the pair
    (supported DOFs account F_r in the boundary work). Adjusts the events since k0
    (EV: Events, P: Particles, BC: Boundary, B: BondArrays; dem.layout)."""
    ev_int, ev_flt, ev_count, v, fixed, bi, bj = EV.ev_int, EV.ev_flt, EV.ev_count, P.v, BC.fixed, B.i, B.j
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
def _sync(v, f, fext, ramp, m, g, k, p, dt):
    return v[k, p] + 0.5 * dt * (f[k, p] + ramp * fext[k, p] + m[k, p] * g) / m[k, p]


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
def _take_kinetic(buf, n, amount, v, f, fext, ramp, m, gx, gy, dt, drain):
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
        Px += m[0, p] * _sync(v, f, fext, ramp, m, gx, 0, p, dt)
        Py += m[1, p] * _sync(v, f, fext, ramp, m, gy, 1, p, dt)
    Vx = Px / M
    Vy = Py / M
    krel = 0.0
    for a in range(n):
        p = buf[a]
        ux = _sync(v, f, fext, ramp, m, gx, 0, p, dt) - Vx
        uy = _sync(v, f, fext, ramp, m, gy, 1, p, dt) - Vy
        krel += 0.5 * m[0, p] * (ux * ux + uy * uy)
    take = min(amount, drain * krel)
    if take <= 0.0:
        return 0.0
    lam = np.sqrt(1.0 - take / krel)
    for a in range(n):
        p = buf[a]
        v[0, p] += (lam - 1.0) * (_sync(v, f, fext, ramp, m, gx, 0, p, dt) - Vx)
        v[1, p] += (lam - 1.0) * (_sync(v, f, fext, ramp, m, gy, 1, p, dt) - Vy)
    return take


@njit(**FAST)
def _give_impulse(i, j, dx, dy, energy, v, f, fext, ramp, m, fixed, gx, gy, dt):
    """Impulses -J d on i and +J d on j changing the kinetic energy of their free
    components by `energy`: J w + J^2 a = energy with w = sum over free components of
    -/+ v_c d_c (= (v_j - v_i).d when both discs are free) and a = sum of d_c^2/(2 m), root
    J = (-w + sqrt(w^2 + 4 a energy))/(2a) (energy > 0: the recoil J > 0; energy < 0: the
    small J < 0 that brakes an opening pair, w > 0, real while w^2/(4a) covers -energy). A
    supported component keeps its velocity (its support takes its share of the impulse:
    momentum is kept when both discs are free). False, and nothing done, where no such J
    exists or every component is supported."""
    norm = np.sqrt(dx * dx + dy * dy)
    if norm == 0.0:
        return False
    w = 0.0
    a = 0.0
    for c in range(2):
        dc = (dx if c == 0 else dy) / norm
        g = gx if c == 0 else gy
        if not fixed[c, i]:
            w -= dc * _sync(v, f, fext, ramp, m, g, c, i, dt)
            a += 0.5 * dc * dc / m[c, i]
        if not fixed[c, j]:
            w += dc * _sync(v, f, fext, ramp, m, g, c, j, dt)
            a += 0.5 * dc * dc / m[c, j]
    disc = w * w + 4.0 * a * energy
    if a == 0.0 or (energy < 0.0 and (w <= 0.0 or disc < 0.0)):
        return False
    J = (-w + np.sqrt(disc)) / (2.0 * a)
    for c in range(2):
        dc = (dx if c == 0 else dy) / norm
        if not fixed[c, i]:
            v[c, i] -= J * dc / m[c, i]
        if not fixed[c, j]:
            v[c, j] += J * dc / m[c, j]
    return True


@njit(**FAST)
def correct_breaks(k0, EV, P, BC, ramp, gx, gy, dt, B, FR, ledger):
    """Settle the breaks recorded since event k0 (module docstring): a softening bond's
    tensile separation returns its release, dE = -E_r, by the impulse; with the
    correction on (FR: Fracture), every other break is charged dE = G_f A_c - E_r."""
    ev_int, ev_flt, ev_count = EV.ev_int, EV.ev_flt, EV.ev_count
    v, f, m, fext, fixed = P.v, P.f, P.m, BC.fext, BC.fixed
    bi, bj, area, state, gf = B.i, B.j, B.area, B.state, B.gf
    model, on, adj_ptr, adj_bond, owed, drain = FR.model, FR.on, FR.adj_ptr, FR.adj_bond, FR.owed, FR.drain
    buf = np.empty(GROUP_MAX, np.int64)
    for k in range(k0, ev_count[0]):
        b = ev_int[k, 0]
        separated = model == SOFTENING and ev_int[k, 2] == BROKEN_TENSILE
        if not (on or separated):
            continue
        dE = (0.0 if separated else gf[b] * area[b]) - ev_flt[k, EV_RELEASED]
        ledger[D_FRAC] += dE
        if dE < 0.0 or separated:
            if not _give_impulse(bi[b], bj[b], ev_flt[k, EV_FX], ev_flt[k, EV_FY], -dE,
                                 v, f, fext, ramp, m, fixed, gx, gy, dt):
                ledger[D_FRAC] -= dE  # no impulse possible: the break stays as released
        elif dE > 0.0:
            n = _group(b, bi, bj, state, adj_ptr, adj_bond, fixed, buf)
            taken = _take_kinetic(buf, n, dE, v, f, fext, ramp, m, gx, gy, dt, drain)
            owed[b] += dE - taken
            ledger[BANK] -= dE - taken


@njit(**FAST)
def drain_bank(P, BC, ramp, gx, gy, dt, B, FR, ledger):
    """Take owed fracture energy from the kinetic energy that has appeared since."""
    v, f, m, fext, fixed = P.v, P.f, P.m, BC.fext, BC.fixed
    bi, bj, state = B.i, B.j, B.state
    adj_ptr, adj_bond, owed, drain = FR.adj_ptr, FR.adj_bond, FR.owed, FR.drain
    buf = np.empty(GROUP_MAX, np.int64)
    for b in range(owed.shape[0]):
        if owed[b] > 0.0:
            n = _group(b, bi, bj, state, adj_ptr, adj_bond, fixed, buf)
            taken = _take_kinetic(buf, n, owed[b], v, f, fext, ramp, m, gx, gy, dt, drain)
            owed[b] -= taken
            ledger[BANK] += taken
