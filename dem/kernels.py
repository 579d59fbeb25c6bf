"""Numba kernels of the explicit bonded-particle model (one time step = forces + update).

Arrays are structures of arrays: q, v, f, m have shape (3, n) with rows x, y, theta
(generalised coordinates, velocities at half steps, forces/moments, mass/inertia).

Pair kinematics (docs/theory.md, 'Conventions'): n = (x_j - x_i)/d, t = (-n_y, n_x), normal opening
dn = d - L0 (> 0 in tension), shear increment dus = [(v_j - v_i).t - l_i w_i - l_j w_j] dt
with lever arms l_i = d r_i/(r_i + r_j), l_j = d - l_i. Forces: Fn = kn dn, Fs = ks us;
on i: +(Fn n + Fs t), on j: the opposite; moments l_i Fs on i and l_j Fs on j
(generalised forces of U = 1/2 kn dn^2 + 1/2 ks us^2).

Ledger slots: W_EXT, D_* and BANK accumulate; U_*, KINETIC are the current values.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from brittle.dem.fracture import correct_breaks, drain_bank, release_consistency, separation_kink, softening_update
from brittle.dem.layout import (  # noqa: F401
    BANK,
    BLOWUP,
    BLOWUP_FACTOR,
    D_DAMP,
    D_FRAC,
    D_FRIC,
    DIAG_SIZE,
    DRIFT_FRACTION,
    ENERGY_FLOOR,
    EV_FX,
    EV_FY,
    EV_MI,
    EV_MJ,
    EV_RELEASED,
    EV_STORED,
    EV_X,
    EV_Y,
    EXACT,
    FAST,
    FAST_UPDATE,
    KINETIC,
    LEDGER_SIZE,
    MAX_DRIFT,
    MAX_SPEED,
    N_FREE,
    N_PAIRS,
    NOT_FINITE,
    OK,
    REBUILD,
    RUNAWAY,
    RUNAWAY_FRACTION,
    SOFTENING,
    SQRT2,
    SUM_PAIR_FORCE,
    SUM_UNBALANCED,
    U_BOND,
    U_CONTACT,
    W_EXT,
)


@njit(inline="always", **FAST)
def pair_frame(q, i, j, ratio_i):
    """Distance d, normal (nx, ny) from i to j, lever arms l_i = d ratio_i and l_j = d - l_i."""
    dx = q[0, j] - q[0, i]
    dy = q[1, j] - q[1, i]
    d = np.sqrt(dx * dx + dy * dy)
    inv = 1.0 / d
    nx = dx * inv
    ny = dy * inv
    li = d * ratio_i
    return d, nx, ny, li, d - li


@njit(inline="always", **FAST)
def shear_rate(v, i, j, nx, ny, li, lj):
    """Tangential relative velocity (v_j - v_i).t - l_i w_i - l_j w_j."""
    return (v[0, j] - v[0, i]) * (-ny) + (v[1, j] - v[1, i]) * nx - li * v[2, i] - lj * v[2, j]


@njit(inline="always", **FAST)
def apply_pair(f, i, j, fn, fs, nx, ny, li, lj):
    """Add the pair force Fn n + Fs t on i, its opposite on j, and the moments l_i Fs,
    l_j Fs; returns |Fn| + |Fs|."""
    fx = fn * nx - fs * ny
    fy = fn * ny + fs * nx
    f[0, i] += fx
    f[1, i] += fy
    f[0, j] -= fx
    f[1, j] -= fy
    f[2, i] += li * fs
    f[2, j] += lj * fs
    return abs(fn) + abs(fs)


@njit(inline="always", **FAST)
def slip_loss(ks, us, trial, s):
    """Energy a Coulomb-capped shear spring dissipates in a step, as the leapfrog books
    it: the trapezoid work of its force over the increment (trial - us) less the change
    of its stored energy, 1/2 ks (us + s)(trial - us) - 1/2 ks (s^2 - us^2)
    = 1/2 ks (us + s)(trial - s); zero while elastic (s = trial), mu |Fn| x slip in steady
    sliding, 1/2 ks us trial when the contact opens (s = 0)."""
    return 0.5 * ks * (us + s) * (trial - s)


@njit(inline="always", **FAST)
def coulomb_cap(ks, us, trial, cap):
    """A Coulomb-capped shear spring's displacement and the energy its slip dissipates:
    (trial, 0) while ks |trial| <= cap, else (sgn(trial) cap/ks, slip_loss)."""
    if abs(ks * trial) > cap:
        capped = cap / ks if trial > 0 else -cap / ks
        return capped, slip_loss(ks, us, trial, capped)
    return trial, 0.0


@njit(inline="always", **FAST)
def _frictional(dn, us, dus, kn, ks, mu):
    """Compression-only normal spring and Coulomb-capped shear spring, from the stored
    shear displacement us and this step's increment dus (trial s* = us + dus, capped to
    s = sgn(s*) mu |Fn|/ks when ks |s*| > mu |Fn|; an open contact stores nothing: s = 0).

    Returns Fn, Fs, s, the stored energy and the energy dissipated (slip_loss).
    """
    if dn >= 0.0:
        return 0.0, 0.0, 0.0, 0.0, slip_loss(ks, us, us + dus, 0.0)
    fn = kn * dn
    s, lost = coulomb_cap(ks, us, us + dus, -mu * fn)
    fs = ks * s
    return fn, fs, s, 0.5 * (kn * dn * dn + ks * s * s), lost


@njit(**FAST)
def bond_forces(P, B, model, mu, dt, step, measure, EV, ledger, diag):
    """Add bond forces to P.f (P: Particles, B: BondArrays, EV: Events); break bonds that
    reach their strength; broken bonds act
    as frictional contacts with zero-force distance L0. Strengths as forces: tensile
    f_t = sigma_t A_c, Mohr-Coulomb |Fs| < f_c - Fn tan(phi) with f_c = c A_c (Fn > 0 in
    tension). The stored energies (ledger U_BOND, U_CONTACT) and the force sum (diag
    SUM_PAIR_FORCE) are summed only when `measure` (dissipation is booked every step).
    Every break is recorded:
    ev_int[k] = (bond, step, mode), ev_flt[k] = (stored energy, x_mid, y_mid).
    Model SOFTENING: tension softens linearly to the opening w_f = 2 G_f/sigma_t
    (dem.fracture.softening_update), the bond separates at w_f (its release, less the
    trapezoid's miss at the kink, dem.fracture.separation_kink, is returned by
    dem.fracture.correct_breaks); shear stays brittle.
    A bond that breaks at x_n is released at x_n: f holds the force after the release,
    fr the force released (bond force minus the contact force that replaces it), so the
    boundary work can integrate the force before the release up to x_n and after it on."""
    q, v, f, fr = P.q, P.v, P.f, P.fr
    bi, bj, L0, ratio_i, area, kn, ks, us, state = B.i, B.j, B.L0, B.ratio, B.area, B.kn, B.ks, B.us, B.state
    f_t, f_c, tan_phi, w, gf = B.f_t, B.f_c, B.tan_phi, B.w, B.gf
    ev_int, ev_flt, ev_count = EV.ev_int, EV.ev_flt, EV.ev_count
    u_bond = 0.0
    u_cont = 0.0
    fsum = 0.0
    for b in range(bi.shape[0]):
        i = np.uint64(bi[b])  # unsigned: no negative-index wraparound in the gathers
        j = np.uint64(bj[b])
        d, nx, ny, li, lj = pair_frame(q, i, j, ratio_i[b])
        dn = d - L0[b]
        dus = shear_rate(v, i, j, nx, ny, li, lj) * dt
        s = us[b] + dus
        if state[b] == 0:
            fs = ks[b] * s
            mode = 0
            kink = 0.0
            if model == SOFTENING and gf[b] > 0.0:
                a = area[b]  # loaded here only: the brittle path streams one array fewer
                fn, w_new, dissipated, separated = softening_update(dn, w[b], kn[b], a, f_t[b] / a, gf[b])
                ledger[D_FRAC] += dissipated
                if separated:
                    mode = 1
                    kink = separation_kink(q, v, dt, i, j, L0[b], kn[b], w[b], w_new, fn, dissipated)
                w[b] = w_new
            else:
                fn = kn[b] * dn
                if fn >= f_t[b]:
                    mode = 1
            if mode == 0 and abs(fs) >= f_c[b] - fn * tan_phi[b]:
                mode = 2
            if mode == 0:
                us[b] = s
                f_abs = apply_pair(f, i, j, fn, fs, nx, ny, li, lj)
                if measure:
                    u_bond += 0.5 * (fn * fn / kn[b] + fs * s)
                    fsum += f_abs
                continue
            e_stored = 0.5 * (fn * fn / kn[b] + fs * s)
            state[b] = mode
            k = ev_count[0]
            ev_int[k, 0] = b
            ev_int[k, 1] = step
            ev_int[k, 2] = mode
            ev_flt[k, EV_STORED] = e_stored
            ev_flt[k, EV_X] = 0.5 * (q[0, i] + q[0, j])
            ev_flt[k, EV_Y] = 0.5 * (q[1, i] + q[1, j])
            ev_count[0] = k + 1
            fn_b = fn
            fs_b = fs
            fn, fs, s, e_c, lost = _frictional(dn, s, 0.0, kn[b], ks[b], mu)
            apply_pair(fr, i, j, fn_b - fn, fs_b - fs, nx, ny, li, lj)
            ev_flt[k, EV_RELEASED] = e_stored - e_c - kink  # all the contact does not retain
            ev_flt[k, EV_FX] = (fn_b - fn) * nx - (fs_b - fs) * ny
            ev_flt[k, EV_FY] = (fn_b - fn) * ny + (fs_b - fs) * nx
            ev_flt[k, EV_MI] = li * (fs_b - fs)
            ev_flt[k, EV_MJ] = lj * (fs_b - fs)
            ledger[D_FRAC] += e_stored - e_c - kink
        else:
            fn, fs, s, e_c, lost = _frictional(dn, us[b], dus, kn[b], ks[b], mu)
            ledger[D_FRIC] += lost
        us[b] = s
        u_cont += e_c
        if fn != 0.0:
            fsum += apply_pair(f, i, j, fn, fs, nx, ny, li, lj)
    if measure:
        ledger[U_BOND] = u_bond
        ledger[U_CONTACT] = u_cont
        diag[SUM_PAIR_FORCE] = fsum
        diag[N_PAIRS] = bi.shape[0]


@njit(**FAST)
def contact_forces(P, C, mu, dt, measure, ledger, diag):
    """Add forces of unbonded contacts C (ContactArrays: compression-only, Coulomb
    friction) to P.f; the stored energy and the force sum are added to the ledger / diag
    when `measure`."""
    q, v, f = P.q, P.v, P.f
    ci, cj, ratio_i, L0, kn, ks, us = C.i, C.j, C.ratio, C.L0, C.kn, C.ks, C.us
    u = 0.0
    fsum = 0.0
    for c in range(ci.shape[0]):
        i = np.uint64(ci[c])
        j = np.uint64(cj[c])
        d, nx, ny, li, lj = pair_frame(q, i, j, ratio_i[c])
        fn, fs, s, e_c, lost = _frictional(d - L0[c], us[c], shear_rate(v, i, j, nx, ny, li, lj) * dt,
                                           kn[c], ks[c], mu)
        us[c] = s
        u += e_c
        ledger[D_FRIC] += lost
        if fn != 0.0:
            fsum += apply_pair(f, i, j, fn, fs, nx, ny, li, lj)
    if measure:
        ledger[U_CONTACT] += u
        diag[SUM_PAIR_FORCE] += fsum
        diag[N_PAIRS] += ci.shape[0]


@njit(inline="always", **FAST)
def _damping_force(vm, fk, mass, local_damping, viscous_damping):
    """F_d = -c m v- - a |F| sgn(v-) (sgn 0 = 0), branch-free so that loops vectorise."""
    return -viscous_damping * mass * vm - local_damping * abs(fk) * ((vm > 0.0) * 1.0 - (vm < 0.0) * 1.0)


@njit(**EXACT)
def abs_max(x, count):
    """max |x| over the first `count` entries of a C-contiguous float64 array, NaN if one
    is NaN: the bit patterns of |x| order like the values (NaN above inf), so an integer
    max does it (and vectorises, unlike a float max under IEEE semantics)."""
    bits = x.reshape(-1).view(np.int64)
    top = 0
    for e in range(count):
        a = bits[e] & 0x7FFFFFFFFFFFFFFF
        top = a if a > top else top
    return np.array([top]).view(np.float64)[0]


@njit(**FAST_UPDATE)
def _free_unbalanced(f, m, free_minv, gx, gy):
    """Sum of |F + m g| over the free translational DOFs, and their count."""
    unb = 0.0
    nfree = 0.0
    for k in range(2):
        g = gx if k == 0 else gy
        for p in range(f.shape[1]):
            on = 1.0 if free_minv[k, p] != 0.0 else 0.0
            unb += abs(f[k, p] + m[k, p] * g) * on
            nfree += on
    return unb, nfree


@njit(**FAST_UPDATE)
def integrate(P, BC, gx, gy, ramp, dt, local_damping, viscous_damping, ledger, diag, measure=True):
    """Central-difference (leapfrog) update of every DOF of P (Particles) with its supports
    and loads BC (Boundary).

    Free DOF (free_minv = 1/m; 0 on boundary DOFs): v+ = v- + dt (F + m g + F_d)/m with
    local damping F_d = -a |F| sgn(v-) and viscous damping F_d = -c m v-; gravity work
    m g dx. Boundary DOFs (bk, bp: component and particle) are supported/prescribed (v+ =
    ramp vpres, reaction R = m (v+ - v-)/dt - F) or carry an applied load ramp fext; their
    work is the trapezoid of the external force (fext + R) over the last interval, with
    the reaction before the release of broken bonds (fr) at its end; x += dt v+. Kinetic
    energy at the full step is the leapfrog invariant 1/2 m v- v+; its change over a step,
    1/2 m v_(n-1/2) (v_(n+1/2) - v_(n-3/2)), sees each force at x_n over the midpoint
    displacement dt (v- + v+)/2, so the damping's work is booked over that (booked over
    dt v+ alone it misses 1/2 F_d (dx_(n-1/2) - dx_(n+1/2)) a step, which does not cancel
    where F_d jumps: local damping at every reversal). diag[MAX_DRIFT] grows
    by sqrt(2) max|v_x|, |v_y| dt (a bound on any disc's displacement since the last
    contact search). The pass over all DOFs is branch-free (masked by free_minv != 0) so
    that it vectorises. The unbalanced force (diag SUM_UNBALANCED, N_FREE), read only
    between calls, is summed only when `measure` (the last step of a call).
    """
    q, v, f, fr, m = P.q, P.v, P.f, P.fr, P.m
    free_minv, bk, bp, fixed, vpres = BC.free_minv, BC.bk, BC.bp, BC.fixed, BC.vpres
    fext, fb_prev, dx_prev = BC.fext, BC.fb_prev, BC.dx_prev
    n = q.shape[1]
    ke = 0.0
    w = 0.0
    dd = 0.0
    unb = 0.0
    nfree = 0.0
    damped = local_damping != 0.0 or viscous_damping != 0.0  # hoisted: undamped runs skip it
    for k in range(3):
        g = gx if k == 0 else (gy if k == 1 else 0.0)
        for p in range(n):
            vm = v[k, p]
            mass = m[k, p]
            fk = f[k, p] + mass * g
            fd = _damping_force(vm, fk, mass, local_damping, viscous_damping) if damped else 0.0
            vp = vm + dt * (fk + fd) * free_minv[k, p]
            on = 1.0 if free_minv[k, p] != 0.0 else 0.0
            dx = dt * vp * on
            ke += 0.5 * mass * vm * vp * on
            dd -= fd * 0.5 * dt * (vm + vp) * on
            w += mass * g * dx
            v[k, p] = vp
            q[k, p] += dx
    for e in range(bk.shape[0]):
        k = bk[e]
        p = bp[e]
        vm = v[k, p]
        mass = m[k, p]
        fk = f[k, p] + ramp * fext[k, p] + mass * (gx if k == 0 else (gy if k == 1 else 0.0))
        if fixed[k, p]:
            vp = ramp * vpres[k, p]
            fb = mass * (vp - vm) / dt - f[k, p]  # fext + m g + reaction
            w += 0.5 * (fb_prev[k, p] + fb - fr[k, p]) * dx_prev[k, p]
        else:
            fd = _damping_force(vm, fk, mass, local_damping, viscous_damping)
            vp = vm + dt * (fk + fd) / mass
            fb = fk - f[k, p]  # ramp fext + m g
            w += 0.5 * (fb_prev[k, p] + fb) * dx_prev[k, p]
            dd -= fd * 0.5 * dt * (vm + vp)
            if measure and k < 2:
                unb += abs(fk)
                nfree += 1
        fb_prev[k, p] = fb
        dx_prev[k, p] = dt * vp
        ke += 0.5 * mass * vm * vp
        v[k, p] = vp
        q[k, p] += dt * vp
    vmax = abs_max(v, 2 * n)
    ledger[KINETIC] = ke
    ledger[W_EXT] += w
    ledger[D_DAMP] += dd
    if measure:
        free_unb, free_n = _free_unbalanced(f, m, free_minv, gx, gy)
        diag[SUM_UNBALANCED] = free_unb + unb
        diag[N_FREE] = free_n + nfree
    diag[MAX_DRIFT] += SQRT2 * vmax * dt
    diag[MAX_SPEED] = vmax


@njit(**FAST)
def ramp_factor(step, ramp_steps):
    """Linear ramp of prescribed velocities and loads: min(1, (step + 1)/ramp_steps)."""
    return 1.0 if ramp_steps <= 0 else min(1.0, (step + 1.0) / ramp_steps)


@njit(**FAST)
def pair_step(step, ctrl, P, B, C, FR, EV, ledger, diag, measure=True):
    """Zero the forces and add those of bonds B and contacts C (stored energies and force
    sums only when `measure`: the last step of a call); ctrl: Controls, FR: Fracture.
    Returns the number of break events before this step."""
    P.f[:, :] = 0.0
    k0 = EV.ev_count[0]
    bond_forces(P, B, FR.model, ctrl.mu, ctrl.dt, step, measure, EV, ledger, diag)
    contact_forces(P, C, ctrl.mu, ctrl.dt, measure, ledger, diag)
    return k0


@njit(**FAST)
def update_step(k0, ramp, ctrl, P, BC, B, FR, EV, ledger, diag, measure=True):
    """Settle this step's breaks (dem.fracture.correct_breaks: with the correction on, or
    a softening bond's separation) and drain the bank (correction on), then integrate the
    DOFs (the unbalanced force only when `measure`) and clear the released forces of the
    bonds broken in this step."""
    dt, gx, gy = ctrl.dt, ctrl.gx, ctrl.gy
    release_consistency(k0, EV, P, BC, dt, B, ledger)
    if EV.ev_count[0] > k0 and (FR.on or FR.model == SOFTENING):  # per break only: the idle step skips it
        correct_breaks(k0, EV, P, BC, ramp, gx, gy, dt, B, FR, ledger)
    if FR.on:
        drain_bank(P, BC, ramp, gx, gy, dt, B, FR, ledger)
    integrate(P, BC, gx, gy, ramp, dt, ctrl.local_damping, ctrl.viscous_damping, ledger, diag, measure)
    fr, bi, bj, ev_int = P.fr, B.i, B.j, EV.ev_int
    for k in range(k0, EV.ev_count[0]):
        b = ev_int[k, 0]
        fr[:, bi[b]] = 0.0
        fr[:, bj[b]] = 0.0


@njit(**EXACT)
def stale(q, q_ref, diag, drift_limit):
    """The drift bound reached drift_limit: is the contact list stale? True if a disc
    really moved more than drift_limit since the search at q_ref; else the bound is reset
    to the largest true displacement."""
    top = 0.0
    for p in range(q.shape[1]):
        dx = q[0, p] - q_ref[0, p]
        dy = q[1, p] - q_ref[1, p]
        top = max(top, dx * dx + dy * dy)
    if top > drift_limit * drift_limit:
        return True
    diag[MAX_DRIFT] = np.sqrt(top)
    return False


@njit(**EXACT)
def step_status(kinetic, work, base, diag, drift_limit, dt, dx_limit, q, q_ref):
    """NOT_FINITE; BLOWUP (kinetic energy above BLOWUP_FACTOR x (boundary work + the energy
    at the start of the call `base`): energy is being created); RUNAWAY (a disc moved more
    than dx_limit in one step: contacts and the integrator no longer resolve it);
    REBUILD (a disc q moved more than drift_limit since the contact search at q_ref,
    checked when the drift bound reaches it); or OK."""
    if not np.isfinite(kinetic) or not np.isfinite(work):
        return NOT_FINITE
    if kinetic > BLOWUP_FACTOR * (abs(work) + base) + ENERGY_FLOOR:
        return BLOWUP
    if diag[MAX_SPEED] * dt > dx_limit:
        return RUNAWAY
    if diag[MAX_DRIFT] > drift_limit and stale(q, q_ref, diag, drift_limit):
        return REBUILD
    return OK


@njit(**FAST)
def finish_step(k0, ramp, last, ctrl, P, BC, B, FR, EV, q_ref, base, ledger, diag, kinetic_other, work_other):
    """The second half of a step, after every force is in P.f: update_step, then the
    watchdog's step_status, with the kinetic energy and boundary work of other bodies
    (a coupling's platens; 0 for particles alone) added to the particles'."""
    update_step(k0, ramp, ctrl, P, BC, B, FR, EV, ledger, diag, last)
    return step_status(ledger[KINETIC] + kinetic_other, ledger[W_EXT] + work_other, base, diag, ctrl.drift_limit,
                       ctrl.dt, ctrl.dx_limit, P.q, q_ref)


@njit(**FAST)
def advance(nsteps, step0, ctrl, P, BC, B, C, FR, EV, q_ref, base, ledger, diag):
    """Run up to nsteps explicit steps: pair_step, then finish_step. Returns (steps done,
    status), the status of step_status when it is not OK (REBUILD only when the contact
    list is stale) (base: the total energy at the start of the call). The stored energies
    and force sums are those of the last step (measured there only)."""
    for s in range(nsteps):
        step = step0 + s
        last = s == nsteps - 1
        k0 = pair_step(step, ctrl, P, B, C, FR, EV, ledger, diag, last)
        status = finish_step(k0, ramp_factor(step, ctrl.ramp_steps), last, ctrl, P, BC, B, FR, EV, q_ref,
                             base, ledger, diag, 0.0, 0.0)
        if status != OK:
            return s + 1, status
    return nsteps, OK
