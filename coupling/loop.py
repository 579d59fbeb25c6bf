"""The coupled time loop: particles, interface and platens exchange forces every step.

Per step: particle pair forces -> interface forces on discs and platen nodes ->
FE internal forces -K u (dynamic FE platens) -> leapfrog update of the platen nodes
and of the particles (dem's update, the same scheme for both). Quasi-static FE
platens are frozen inside a call; the caller re-solves them between calls.
"""
from __future__ import annotations

from numba import njit

from brittle.coupling.interface import interface_forces
from brittle.dem import kernels as kr
from brittle.dem.kernels import FAST

P_STRAIN = 7  # ledger slot of the platens that holds their strain energy (BANK is unused there)


@njit(**FAST)
def fe_internal(indptr, indices, data, pq, pq0, pf):
    """pf -= K u for DOF 2a + c (u: node displacement); returns 1/2 u.K u."""
    nn = pq.shape[1]
    e = 0.0
    for row in range(2 * nn):
        acc = 0.0
        for k in range(indptr[row], indptr[row + 1]):
            col = indices[k]
            acc += data[k] * (pq[col % 2, col // 2] - pq0[col % 2, col // 2])
        a = row // 2
        c = row % 2
        pf[c, a] -= acc
        e += 0.5 * acc * (pq[c, a] - pq0[c, a])
    return e


@njit(**FAST)
def coupled_advance(nsteps, step0, dt, ramp_steps, P, BC, gx, gy, local_damping, viscous_damping,
                    drift_limit, q_ref, base, dx_limit, B, C, FR, mu, EV, ledger, diag, r,
                    PP, PBC, pq0, K, dynamic, pledger, pdiag, I, mu_i, iout):
    """Up to nsteps coupled steps; returns (steps done, status) like dem's advance (the
    particles' stored energies measured at the last step). PP, PBC: platen nodes and
    their supports/loads (dem layout, dem.simulation.boundary_dofs); I: interface arrays
    (face_start, face_sign, fX0, fowner, cp, cf, g0, us, kn, ks, kinds)."""
    q, v, f, fr, m = P
    pq, pv, pf, pfr, pm = PP
    face_start, face_sign, fX0, fowner, cp, cf, g0, us, kn, ks, kinds = I
    bk = PBC[1]
    bp = PBC[2]
    indptr, indices, data = K
    for s in range(nsteps):
        step = step0 + s
        k0 = kr.pair_step(step, dt, P, B, C, FR, mu, EV, ledger, diag, s == nsteps - 1)
        pf[:, :] = 0.0
        interface_forces(q, v, f, r, pq, pq0, pv, pf, face_start, face_sign, fX0, fowner,
                         cp, cf, g0, us, kn, ks, kinds, mu_i, dt, iout)
        ramp = kr.ramp_factor(step, ramp_steps)
        if dynamic:
            pledger[P_STRAIN] = fe_internal(indptr, indices, data, pq, pq0, pf)
            kr.integrate(pq, pv, pf, pfr, pm, PBC[0], bk, bp, PBC[3], PBC[4], PBC[5], PBC[6], PBC[7],
                         0.0, 0.0, ramp, dt, local_damping, viscous_damping, pledger, pdiag, s == nsteps - 1)
        kr.update_step(k0, ramp, dt, P, BC, gx, gy, local_damping, viscous_damping, B, FR, EV, ledger, diag,
                       s == nsteps - 1)
        status = kr.step_status(ledger[kr.KINETIC] + pledger[kr.KINETIC], ledger[kr.W_EXT] + pledger[kr.W_EXT],
                                base, diag, drift_limit, dt, dx_limit, q, q_ref)
        if status != kr.OK:
            return s + 1, status
    return nsteps, kr.OK
