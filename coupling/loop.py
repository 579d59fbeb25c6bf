"""The coupled time loop: particles, interface and platens exchange forces every step.

Per step: particle pair forces -> interface forces on discs and platen nodes ->
FE internal forces -K u (dynamic FE platens) -> leapfrog update of the platen nodes
and of the particles (dem's update, the same scheme for both). Quasi-static FE
platens are frozen inside a call; the caller re-solves them between calls.
"""
from __future__ import annotations

from collections import namedtuple

from numba import njit

from brittle.coupling.interface import interface_forces
from brittle.dem import kernels as kr
from brittle.dem.kernels import FAST

P_STRAIN = 7  # ledger slot of the platens that holds their strain energy (BANK is unused there)
# the platens' nodes as the loop takes them: Particles and Boundary bundles of dem's layout
# (2 rows used), reference positions, the FE stiffness in CSR, whether they are dynamic,
# their ledger and diagnostics
Platens = namedtuple("Platens", "P BC q0 indptr indices data dynamic ledger diag")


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
def platen_forces(ramp, last, ctrl, P, r, PL, I, mu_i, iout):
    """The platens' part of a coupled step, between the particles' pair forces and their
    update: interface forces on discs and nodes, then (dynamic FE platens) the FE internal
    forces -K u and the nodes' leapfrog update. Returns the platens' kinetic energy and
    boundary work for the watchdog."""
    pq, pf = PL.P.q, PL.P.f
    pf[:, :] = 0.0
    interface_forces(P.q, P.v, P.f, r, pq, PL.q0, PL.P.v, pf, I, mu_i, ctrl.dt, iout)
    if PL.dynamic:
        PL.ledger[P_STRAIN] = fe_internal(PL.indptr, PL.indices, PL.data, pq, PL.q0, pf)
        kr.integrate(PL.P, PL.BC, 0.0, 0.0, ramp, ctrl.dt, ctrl.local_damping, ctrl.viscous_damping, PL.ledger,
                     PL.diag, last)
    return PL.ledger[kr.KINETIC], PL.ledger[kr.W_EXT]


@njit(**FAST)
def coupled_advance(nsteps, step0, ctrl, P, BC, B, C, FR, EV, TH, q_ref, base, ledger, diag, r, PL, I, mu_i, iout):
    """Up to nsteps coupled steps: dem's pair_step, platen_forces, dem's finish_step; returns
    (steps done, status) like dem's advance. PL: the platens (Platens), I: the interface
    contacts (coupling.interface.Interface), iout: the interface ledger."""
    for s in range(nsteps):
        step = step0 + s
        last = s == nsteps - 1
        k0 = kr.pair_step(step, ctrl, P, B, C, FR, EV, ledger, diag, last, TH)
        ramp = kr.ramp_factor(step, ctrl.ramp_steps)
        kinetic, work = platen_forces(ramp, last, ctrl, P, r, PL, I, mu_i, iout)
        status = kr.finish_step(k0, ramp, last, ctrl, P, BC, B, FR, EV, TH, q_ref, base, ledger, diag, kinetic,
                                work)
        if status != kr.OK:
            return s + 1, status
    return nsteps, kr.OK
