"""Two bonded discs: force-extension, oscillation period, breakage and friction."""
import math

import numpy as np
import pytest

from brittle.checks import InputError
from brittle.dem.bonds import BROKEN_SHEAR, BROKEN_TENSILE, install_bonds
from brittle.dem.material import Material
from brittle.dem.simulation import Simulation

R = 1e-3


@pytest.fixture
def pair(bonded_sim):
    """Factory pair(material, radii, gap, **kw) -> (Simulation, Bonds): two discs on the x
    axis, `gap` apart, bonded."""
    def make(material=Material(E=30e9, nu=0.25), radii=(R, R), gap=0.0, **kw):
        r = np.array(radii, dtype=float)
        x = np.array([0.0, r.sum() + gap])
        return bonded_sim(x, np.zeros(2), r, material, gap + 1e-9, **kw)
    return make


def test_stiffness_rule_and_static_normal_shear(pair):
    sim, b = pair(radii=(R, 2 * R))
    mat = sim.material
    A, L = 2 * R, 3 * R
    assert b.kn[0] == pytest.approx(mat.E * A / L, rel=1e-14)
    assert b.ks[0] == pytest.approx(mat.G * A / L, rel=1e-14)
    sim.fix(0)
    sim.fix(1, dofs=("theta",))
    F = 1e3
    sim.set_load(1, fx=F, fy=2 * F)
    s = sim.solve_static()
    u = s["u"]
    assert u[0, 1] == pytest.approx(F / b.kn[0], rel=1e-12)
    assert u[1, 1] == pytest.approx(2 * F / b.ks[0], rel=1e-12)
    assert s["energy"] == pytest.approx(0.5 * (F ** 2 / b.kn[0] + 4 * F ** 2 / b.ks[0]), rel=1e-12)
    # reactions: force balance and the moment l_i Fs carried by the support of disc 0
    reac = s["reactions"]
    assert reac[0, 0] == pytest.approx(-F, rel=1e-12)
    assert reac[1, 0] == pytest.approx(-2 * F, rel=1e-12)
    l_i = 3 * R * (1 / 3)
    assert reac[2, 0] == pytest.approx(-l_i * 2 * F, rel=1e-10)


def test_explicit_relaxation_matches_force_extension(pair):
    sim, b = pair()
    sim.fix(0)
    sim.fix(1, dofs=("theta",))
    F = 5e2
    sim.set_load(1, fx=F, fy=-F)
    sim.relax(tol=1e-9)
    d = sim.displacement[:, 1]
    assert d[0] == pytest.approx(F / b.kn[0], rel=1e-4)
    assert d[1] == pytest.approx(-F / b.ks[0], rel=1e-4)


def zero_crossing_period(t, s):
    idx = np.flatnonzero((s[:-1] < 0) & (s[1:] >= 0))
    tc = t[idx] - s[idx] * (t[idx + 1] - t[idx]) / (s[idx + 1] - s[idx])
    return np.diff(tc).mean()


@pytest.mark.parametrize("radii", [(R, R), (R, 0.5 * R)])
def test_axial_oscillation_period(radii, pair):
    sim, b = pair(radii=radii, contacts=False, safety=0.05)
    m = sim.m[0]
    m_red = m[0] * m[1] / (m[0] + m[1])
    sim.v[0, 1] = 1e-3
    sim.v[0, 0] = -1e-3 * m[1] / m[0]  # zero momentum
    T_exact = 2 * math.pi * math.sqrt(m_red / b.kn[0])
    ext = []
    t = []
    for _ in range(int(4.5 * T_exact / sim.dt)):
        sim.run(1)
        ext.append(sim.q[0, 1] - sim.q[0, 0] - b.L0[0])
        t.append(sim.time)
    T = zero_crossing_period(np.array(t), np.array(ext))
    assert T == pytest.approx(T_exact, rel=5e-3)
    e = sim.energy()
    assert e["bond_energy"] + e["kinetic_energy"] == pytest.approx(0.5 * m[1] * 1e-6 * (1 + m[1] / m[0]), rel=1e-3)


def pulled_pair(pair, v=1e-3):
    """Two bonded discs (the pair factory), one held, the other pulled along the bond at v
    (tension only)."""
    mat = Material(E=30e9, nu=0.25, tensile_strength=3e6, cohesion=1e9)
    sim, b = pair(material=mat, contacts=False)
    sim.fix(0)
    sim.fix(1, velocity=v, dofs=("x",))
    sim.fix(1, dofs=("y", "theta"))
    return sim, b, mat


def test_tensile_break_at_strength(pair):
    v = 1e-3
    sim, b, mat = pulled_pair(pair, v)
    F_t = mat.tensile_strength * b.area[0]
    steps = int(1.2 * F_t / b.kn[0] / (v * sim.dt))
    sim.run(steps)
    brk = sim.breaks()
    assert list(brk.mode) == [BROKEN_TENSILE]
    e_t = 0.5 * F_t ** 2 / b.kn[0]
    # break detected within one step of the strength being reached
    step_e = F_t * v * sim.dt
    assert e_t <= brk.energy[0] <= e_t + 1.01 * step_e
    # the whole stored energy is booked as fracture dissipation; the ledger closes
    e = sim.energy()
    assert e["fracture_dissipation"] == pytest.approx(brk.energy[0], rel=1e-12)
    assert e["bond_energy"] == 0.0
    assert abs(e["residual"]) < 1e-8 * e["boundary_work"]


def test_break_time_is_the_clock_at_its_step_when_dt_changed(pair):
    """A break's time is the clock at the start of its step, also after the time step
    changed (dynamic relaxation shrinks it meanwhile): not step x the current dt."""
    v = 1e-3
    sim, b, mat = pulled_pair(pair, v)
    dt0 = sim.dt
    to_break = mat.tensile_strength * b.area[0] / b.kn[0] / v  # time until the strength is reached
    sim.run(int(0.5 * to_break / dt0))
    t_half, s_half = sim.time, sim.step_count
    sim.dt = 0.5 * dt0
    sim.run(int(1.2 * to_break / sim.dt))
    brk = sim.breaks()
    assert brk.step.size == 1
    assert brk.time[0] == pytest.approx(t_half + (brk.step[0] - s_half) * 0.5 * dt0, rel=1e-12)
    assert brk.time[0] == pytest.approx(to_break, rel=0.01)


@pytest.mark.parametrize("sigma_n", [0.0, 2e6, 5e6])
def test_shear_break_at_mohr_coulomb_then_sliding(sigma_n, pair):
    mat = Material(E=30e9, nu=0.25, tensile_strength=1e9, cohesion=3e6, friction_angle=30.0)
    sim, b = pair(material=mat, contacts=False, safety=0.3)
    A = b.area[0]
    sim.fix(0)
    sim.fix(1, dofs=("theta",))
    sim.set_load(1, fx=-sigma_n * A)
    sim.relax(tol=1e-10)
    v = 2e-3
    sim.fix(1, dofs=("y",), velocity=v)
    tau_c = mat.cohesion + sigma_n * mat.tan_phi
    s_break = tau_c * A / b.ks[0]
    sim.run(int(1.5 * s_break / (v * sim.dt)))
    brk = sim.breaks()
    assert list(brk.mode) == [BROKEN_SHEAR]
    # stored energy at break: normal + shear parts at the Mohr-Coulomb limit (within a step)
    e_expect = 0.5 * (sigma_n * A) ** 2 / b.kn[0] + 0.5 * (tau_c * A) ** 2 / b.ks[0]
    assert brk.energy[0] == pytest.approx(e_expect, rel=5e-3)
    assert b.state[0] == BROKEN_SHEAR
    sim.run(200)
    fs = b.ks[0] * b.us[0]
    if sigma_n == 0:
        assert fs == 0.0
    else:
        assert abs(fs) == pytest.approx(mat.mu * sigma_n * A, rel=2e-3)
        assert sim.energy()["friction_dissipation"] > 0


def test_timestep_refused_above_limit(pair):
    sim, _ = pair()
    with pytest.raises(InputError, match="dt_crit"):
        sim.dt = 1.0001 * sim.dt_crit
    with pytest.raises(InputError, match="dt_crit"):
        pair(dt=2 * sim.dt_crit)


def oblique_impact(friction_angle, safety):
    """Disc 0 at (1, 1) m/s hits disc 1 at rest (unbonded, 45 degrees); returns the kinetic
    energy before, the ledger after they separated and the final velocities."""
    mat = Material(E=30e9, nu=0.25, friction_angle=friction_angle)
    r = np.array([R, R])
    x = np.array([0.0, 2 * R + 1e-5])
    b = install_bonds(x, np.zeros(2), r, gap=1e-9)
    assert b.n == 0
    sim = Simulation(x, np.zeros(2), r, b, mat, safety=safety, contacts=True, skin=0.5 * R)
    sim.v[:, 0] = [1.0, 1.0, 0.0]
    ke0 = 0.5 * float(np.sum(sim.m * sim.v ** 2))
    sim.run(int(4 * R / (1.0 * sim.dt)))
    assert sim.v[0, 1] > 0.9 and sim.v[0, 0] < 0.1  # it hit and they separated
    return ke0, sim.energy(), sim.v


@pytest.mark.parametrize("safety", [0.8, 0.2])
@pytest.mark.parametrize("friction_angle", [10.0, 30.0])
def test_oblique_impact_books_friction_as_the_kinetic_energy_lost(friction_angle, safety):
    """The friction booked equals the kinetic energy the impact loses, up to what the
    discrete compression-only normal spring itself creates (the same impact without
    friction: +1.9 % of the energy at safety 0.8, resolved in a few steps), to 1e-3."""
    ke0, e0, _ = oblique_impact(0.0, safety)
    created = e0["kinetic_energy"] - ke0
    ke0, e, v = oblique_impact(friction_angle, safety)
    assert np.all(v[2] < 0)  # friction spun both discs
    assert e["contact_energy"] == 0.0
    assert e["friction_dissipation"] > 0.01 * ke0
    lost = ke0 - e["kinetic_energy"]
    assert e["friction_dissipation"] == pytest.approx(lost + created, abs=1e-3 * ke0)
